# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False, cdivision=True
"""Python entry points to the compiled yield-set functions of ``_yield_set.pxd``, on arrays.

``physics.yield_set`` exports them (``project``, ``project_pair``, ``support``);
the kernels cimport the functions of the ``.pxd`` themselves.  Each takes a
table of ``yield_set.yield_set_table`` and numbers or 1-D arrays (broadcast
together) and returns float64 arrays of their common shape.
"""
import numpy as np


def _table(table):
    return np.ascontiguousarray(table, dtype=np.float64)


def _columns(name, *values):
    arrays = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, dtype=np.float64)) for v in values))
    if arrays[0].ndim != 1:
        raise ValueError(f"{name}: must be numbers or 1-D arrays, got shape {arrays[0].shape}")
    return [np.ascontiguousarray(v) for v in arrays]


def _hints(hints, shape):
    """The searches' start indices (int64 of ``shape``, updated in place), or None."""
    if hints is None:
        return None
    if not (isinstance(hints, np.ndarray) and hints.dtype == np.int64 and hints.shape == shape and hints.flags.c_contiguous):
        raise ValueError(f"hints: must be a C-contiguous int64 array of shape {shape}, or None")
    return hints


def project(table, kxx, kyy, kxy, hints=None):
    """Frobenius-nearest tensors of the set to K = (kxx, kyy, kxy) (-), as three arrays (xx, yy, xy).

    A tensor inside the set is returned unchanged.  ``hints``: an int64 array
    of shape (n,), where each tensor's nearest-point search starts, updated in
    place (the kernels keep one per face; the result does not depend on it).
    With hints the inside test starts from the tensor's polar angle, without
    them both searches are binary.
    """
    cdef const double[:, ::1] t = _table(table)
    cdef YieldSet s = yield_set_of(t)
    xx, yy, xy = _columns("kxx, kyy, kxy", kxx, kyy, kxy)
    out_xx, out_yy, out_xy = np.empty_like(xx), np.empty_like(xx), np.empty_like(xx)
    cdef const double[::1] a = xx, b = yy, c = xy
    cdef double[::1] oa = out_xx, ob = out_yy, oc = out_xy
    cdef Py_ssize_t i
    cdef Py_ssize_t[::1] h
    if _hints(hints, (a.shape[0],)) is None:
        with nogil:
            for i in range(a.shape[0]):
                oa[i], ob[i], oc[i] = project_tensor(&s, a[i], b[i], c[i], NULL)
    else:
        h = hints
        with nogil:
            for i in range(a.shape[0]):
                oa[i], ob[i], oc[i] = project_tensor(&s, a[i], b[i], c[i], &h[i])
    return out_xx, out_yy, out_xy


def project_pair(table, k1, k2):
    """Euclidean nearest points of the set to the eigenvalue pairs (k1, k2) (-), in the order given (two arrays)."""
    cdef const double[:, ::1] t = _table(table)
    cdef YieldSet s = yield_set_of(t)
    first, second = _columns("k1, k2", k1, k2)
    out_1, out_2 = np.empty_like(first), np.empty_like(first)
    cdef const double[::1] a = first, b = second
    cdef double[::1] oa = out_1, ob = out_2
    cdef Py_ssize_t i
    with nogil:
        for i in range(a.shape[0]):
            oa[i], ob[i] = pair_projection(&s, a[i], b[i])
    return out_1, out_2


def support(table, dxx, dyy, dxy, hints=None):
    """argmin over K in the set of K : D for the strain rates D = (dxx, dyy, dxy) (any units), as (xx, yy, xy).

    Coaxial with D, the smaller eigenvalue of K on the larger of D; D = 0 gives K = I.  ``hints``: an
    int64 array of shape (n,), the searches' start indices, updated in place (see :func:`project`).
    """
    cdef const double[:, ::1] t = _table(table)
    cdef YieldSet s = yield_set_of(t)
    xx, yy, xy = _columns("dxx, dyy, dxy", dxx, dyy, dxy)
    out_xx, out_yy, out_xy = np.empty_like(xx), np.empty_like(xx), np.empty_like(xx)
    cdef const double[::1] a = xx, b = yy, c = xy
    cdef double[::1] oa = out_xx, ob = out_yy, oc = out_xy
    cdef Py_ssize_t i
    cdef Py_ssize_t[::1] h
    if _hints(hints, (a.shape[0],)) is None:
        with nogil:
            for i in range(a.shape[0]):
                oa[i], ob[i], oc[i] = support_tensor(&s, a[i], b[i], c[i], NULL)
    else:
        h = hints
        with nogil:
            for i in range(a.shape[0]):
                oa[i], ob[i], oc[i] = support_tensor(&s, a[i], b[i], c[i], &h[i])
    return out_xx, out_yy, out_xy
