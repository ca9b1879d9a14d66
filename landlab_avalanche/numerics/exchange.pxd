# The capped deviatoric exchange of one row, for the fused flux stage (advection.flux_stage); see exchange.pyx.
from libc.stdint cimport int8_t, int64_t

from ._bed cimport Dams


ctypedef struct Law:
    # the earth-pressure law of the exchange (``FlowSolver.exchange_law``) and its upsilon table
    int model  # EXCHANGE_MODELS code
    double gamma0, k_min, k_max, cohesion_length, upsilon_max, cos2_phi
    const double* table
    Py_ssize_t n


ctypedef struct Faces:
    # the planes (rows, n_cols; C-contiguous) the faces of one axis read, named along that axis
    const double* qn  # momentum normal to the faces (m2/s)
    const double* qt  # and tangential to them
    const double* h  # H (m)
    const double* p_n  # pressure coefficient p_nn at K = 1 (m/s2)
    const double* b_n  # bed gradient along the normal, and along the face
    const double* b_t
    const double* cos_beta
    const double* mu  # tan(delta)
    const int8_t* status
    Py_ssize_t n_cols
    Py_ssize_t along  # index offset to the next cell along the face (n_cols for X faces, 1 for Y faces)
    double dn, dt_len  # spacing across the faces and along them (m)
    bint x_face


cdef Law law_of(tuple law, table) except *
cdef void faces_of_state(const double* u, const double* t, const double* mu, const int8_t* status, Py_ssize_t n_rows,
                         Py_ssize_t n_cols, double dx, double dy, Faces* fx, Faces* fy) noexcept nogil
cdef void exchange_row(const Faces* fx, const Faces* fy, const Law* law, const int8_t* moving, double* FX, double* FY,
                       const int64_t* spans, Py_ssize_t n_rows, Py_ssize_t r, double dt, const Dams* dm) noexcept nogil
