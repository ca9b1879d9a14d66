# max and min as Python takes them, for every compiled module (physics laws and numerics kernels alike).


cdef inline double larger(double a, double b) noexcept nogil:
    """``max(a, b)`` as Python and the NumPy references take it: ``b`` only if it is larger."""
    return b if b > a else a


cdef inline double smaller(double a, double b) noexcept nogil:
    """``min(a, b)`` as Python and the NumPy references take it: ``b`` only if it is smaller."""
    return b if b < a else a
