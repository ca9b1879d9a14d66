# cython: language_level=3, cdivision=True
"""The numerical flux at a face: central-upwind (Kurganov-Petrova 2007) for the avalanche equations.

At a face with unit normal n (the grid's X or Y direction) the physical flux of
the conserved state (H, Q_n, Q_t, Q_z) is

    F = (H u_n,  H u_n u_n + P_nn,  H u_n u_t + P_nt,  H u_n u_z + P_nz),

where H is the volume per unit horizontal area, ``u_n, u_t`` the horizontal
velocity components normal and tangential to the face, ``u_z`` the vertical
component of the bed-parallel velocity and ``P_nn, P_nt, P_nz`` the face components of the depth-integrated pressure tensor (see
:mod:`landlab_avalanche.numerics.solver`).  With one-sided local speeds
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


def central_upwind_flux(double h_l, double un_l, double ut_l, double uz_l, double c_l, double h_r, double un_r,
                        double ut_r, double uz_r, double c_r):
    """Central-upwind advective flux at one face: mass, then normal, tangential and vertical momentum.

    ``h_*`` are face values of H (m), ``un_*, ut_*, uz_*`` the velocity components
    normal and tangential to the face and vertical (m/s) and ``c_*`` the
    gravity-wave speeds (m/s), which set the one-sided speeds and so the
    numerical viscosity.  The pressure is not in this flux (see the module docstring).
    """
    return central_upwind(h_l, un_l, ut_l, uz_l, c_l, h_r, un_r, ut_r, uz_r, c_r)
