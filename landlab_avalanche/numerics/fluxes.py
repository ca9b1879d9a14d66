"""The numerical flux at a face: central-upwind (Kurganov-Petrova 2007) for the avalanche equations.

At a face with unit normal n (the grid's X or Y direction) the physical flux of
the conserved state (H, Q_n, Q_t) is

    F = (H u_n,  H u_n u_n + P_nn,  H u_n u_t + P_nt),

where H is the volume per unit horizontal area, ``u_n, u_t`` the horizontal
velocity components normal and tangential to the face and ``P_nn, P_nt`` the
face components of the depth-integrated pressure tensor (see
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
def central_upwind_flux(h_l, un_l, ut_l, pnn_l, pnt_l, c_l, h_r, un_r, ut_r, pnn_r, pnt_r, c_r):
    """Central-upwind flux (mass, normal momentum, tangential momentum) at one face.

    ``h_*`` are face values of H (m), ``un_*, ut_*`` velocities (m/s), ``pnn_*, pnt_*``
    pressure-tensor components (m3/s2) and ``c_*`` gravity-wave speeds (m/s).
    """
    a_plus = max(un_l + c_l, un_r + c_r, 0.0)
    a_minus = min(un_l - c_l, un_r - c_r, 0.0)
    spread = a_plus - a_minus
    if spread <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    ql_n = h_l * un_l
    qr_n = h_r * un_r
    ql_t = h_l * ut_l
    qr_t = h_r * ut_r
    w = a_plus * a_minus / spread
    f_h = (a_plus * ql_n - a_minus * qr_n) / spread + w * (h_r - h_l)
    f_n = (a_plus * (ql_n * un_l + pnn_l) - a_minus * (qr_n * un_r + pnn_r)) / spread + w * (qr_n - ql_n)
    f_t = (a_plus * (ql_t * un_l + pnt_l) - a_minus * (qr_t * un_r + pnt_r)) / spread + w * (qr_t - ql_t)
    # each side's own pressure instead of the speed-weighted average (see module docstring)
    jl = a_minus / spread
    jr = a_plus / spread
    return f_h, f_n, f_t, jl * (pnn_r - pnn_l), jl * (pnt_r - pnt_l), jr * (pnn_r - pnn_l), jr * (pnt_r - pnt_l)
