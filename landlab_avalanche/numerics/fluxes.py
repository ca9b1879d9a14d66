"""The numerical flux at a face: central-upwind (Kurganov-Petrova 2007) for the avalanche equations.

At a face with unit normal n (the grid's X or Y direction) the physical flux of
the conserved state (H, Q_n, Q_t, Q_z) is

    F = (H u_n,  H u_n u_n + P_nn,  H u_n u_t + P_nt,  H u_n u_z + P_nz),

where H is the volume per unit horizontal area, ``u_n, u_t`` the horizontal
velocity components normal and tangential to the face, ``u_z`` the vertical
component of the bed-parallel velocity and ``P_nn, P_nt, P_nz`` the face components of the depth-integrated pressure tensor (see
:mod:`landlab_avalanche.numerics.stepping`).  With one-sided local speeds
``a+ = max(u_L + c_L, u_R + c_R, 0)`` and ``a- = min(u_L - c_L, u_R - c_R, 0)``
the central-upwind flux is

    F* = (a+ F_L - a- F_R) / (a+ - a-) + a+ a- / (a+ - a-) (U_R - U_L).

Its pressure part is the speed-weighted average ``(a+ P_L - a- P_R) / (a+ - a-)``.
The momentum of each cell is updated with its *own* face pressure instead:
the left cell sees ``F* + a- (P_R - P_L) / (a+ - a-)`` and the right cell
``F* + a+ (P_R - P_L) / (a+ - a-)`` (the two agree where the reconstruction is
continuous).  A hair-thin margin cell next to a thick one is then pushed only
by its own pressure difference, bounded by the discrete surface slope, so a
heap below its friction angle stays at rest instead of creeping at its foot
(the idea of the hydrostatic reconstruction of Audusse et al. 2004).
"""
from numba import njit


@njit(cache=True, inline="always")
def _momentum_views(a_plus, a_minus, spread, w, h_l, un_l, u_l, p_l, h_r, un_r, u_r, p_r):
    """Flux of one momentum component as seen by the left and by the right cell."""
    q_l = h_l * u_l
    q_r = h_r * u_r
    flux = (a_plus * (q_l * un_l + p_l) - a_minus * (q_r * un_r + p_r)) / spread + w * (q_r - q_l)
    jump = (p_r - p_l) / spread
    return flux + a_minus * jump, flux + a_plus * jump


@njit(cache=True, inline="always")
def central_upwind_flux(
    h_l, un_l, ut_l, uz_l, pnn_l, pnt_l, pnz_l, c_l, h_r, un_r, ut_r, uz_r, pnn_r, pnt_r, pnz_r, c_r
):
    """Central-upwind flux at one face: mass, then (normal, tangential, vertical) momentum twice.

    ``h_*`` are face values of H (m), ``un_*, ut_*, uz_*`` the velocity components
    normal and tangential to the face and vertical (m/s), ``pn*_*`` the
    pressure-tensor components on the face (m3/s2) and ``c_*`` gravity-wave
    speeds (m/s).  Returns the mass flux, the three momentum fluxes seen by the
    left cell and the three seen by the right cell.
    """
    a_plus = max(un_l + c_l, un_r + c_r, 0.0)
    a_minus = min(un_l - c_l, un_r - c_r, 0.0)
    spread = a_plus - a_minus
    if spread <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    w = a_plus * a_minus / spread
    f_h = (a_plus * h_l * un_l - a_minus * h_r * un_r) / spread + w * (h_r - h_l)
    n_l, n_r = _momentum_views(a_plus, a_minus, spread, w, h_l, un_l, un_l, pnn_l, h_r, un_r, un_r, pnn_r)
    t_l, t_r = _momentum_views(a_plus, a_minus, spread, w, h_l, un_l, ut_l, pnt_l, h_r, un_r, ut_r, pnt_r)
    z_l, z_r = _momentum_views(a_plus, a_minus, spread, w, h_l, un_l, uz_l, pnz_l, h_r, un_r, uz_r, pnz_r)
    return f_h, n_l, t_l, z_l, n_r, t_r, z_r
