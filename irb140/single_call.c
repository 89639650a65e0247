/* A CPython extension that calls one of a model's compiled "name_single" functions on one state.

   ctypes costs about 0.5 us per call and 1.5 us per array pointer; this type takes the arrays
   straight from the arguments (exactly numpy.ndarray, native-endian aligned float64, 1-D,
   C-contiguous, of the expected length), packs them
   on the stack, calls the function through its address and returns a new array, all in C.
   Anything else (a list, a batch, a subclass such as a masked array, another dtype or byte order,
   an unaligned view, a bad input the C code reports) returns None,
   and the Python caller takes its checked route, which says what is wrong.

   Built and loaded by irb140.native.single_call_module(), which checks the library's identity
   (irb140_identity_text, appended to this source) before and after loading it. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <stddef.h>
#include <string.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

extern const char irb140_identity_text[];

#define MAX_INPUTS 8
#define MAX_PACKED 4096             /* doubles on the stack at most: 8 inputs of 512 */

typedef long (*plain_function)(const double *, double *);
typedef long (*step_function)(const double *, double, double *);

typedef struct {
    PyObject_HEAD
    vectorcallfunc vectorcall;
    void *function;
    PyObject *owner;                  /* the library the function lives in, kept loaded */
    int inputs;                       /* arrays */
    Py_ssize_t lengths[MAX_INPUTS];
    Py_ssize_t packed;                /* doubles in all */
    int scalar;                       /* 1: a double after the arrays (a step size) */
    int out_ndim;
    npy_intp out_dims[2];
} SingleCall;

static PyObject *single_call(PyObject *callable, PyObject *const *args, size_t nargsf, PyObject *kwnames) {
    SingleCall *self = (SingleCall *)callable;
    Py_ssize_t nargs = PyVectorcall_NARGS(nargsf);
    if (kwnames != NULL || nargs != self->inputs + self->scalar) Py_RETURN_NONE;
    double packed[self->packed];
    double *at = packed;
    for (int k = 0; k < self->inputs; ++k) {
        if (!PyArray_CheckExact(args[k])) Py_RETURN_NONE;
        PyArrayObject *array = (PyArrayObject *)args[k];
        /* a byte-swapped or unaligned array holds float64 that memcpy would misread */
        if (PyArray_TYPE(array) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(array) || !PyArray_ISALIGNED(array)
            || PyArray_NDIM(array) != 1 || PyArray_DIM(array, 0) != self->lengths[k]
            || !PyArray_IS_C_CONTIGUOUS(array)) Py_RETURN_NONE;
        memcpy(at, PyArray_DATA(array), (size_t)self->lengths[k] * sizeof(double));
        at += self->lengths[k];
    }
    double step = 0.0;
    if (self->scalar) {
        if (!PyFloat_CheckExact(args[self->inputs])) Py_RETURN_NONE;
        step = PyFloat_AS_DOUBLE(args[self->inputs]);
    }
    PyObject *result = PyArray_SimpleNew(self->out_ndim, self->out_dims, NPY_DOUBLE);
    if (result == NULL) return NULL;
    double *out = (double *)PyArray_DATA((PyArrayObject *)result);
    long bad = self->scalar ? ((step_function)self->function)(packed, step, out)
                            : ((plain_function)self->function)(packed, out);
    if (bad) {
        Py_DECREF(result);
        Py_RETURN_NONE;
    }
    return result;
}

static void single_dealloc(SingleCall *self) {
    Py_XDECREF(self->owner);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyTypeObject SingleCallType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "irb140_single_call.SingleCall",
    .tp_basicsize = sizeof(SingleCall),
    .tp_dealloc = (destructor)single_dealloc,
    .tp_vectorcall_offset = offsetof(SingleCall, vectorcall),
    .tp_call = PyVectorcall_Call,
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_VECTORCALL,
    .tp_doc = "f(*arrays[, step]) -> new array, or None where the checked Python route must answer",
};

/* make(owner, address, lengths, scalar, out_shape) */
static PyObject *make(PyObject *module, PyObject *args) {
    PyObject *owner, *lengths, *shape;
    unsigned long long address;
    int scalar;
    if (!PyArg_ParseTuple(args, "OKO!pO!", &owner, &address, &PyTuple_Type, &lengths, &scalar, &PyTuple_Type, &shape))
        return NULL;
    Py_ssize_t inputs = PyTuple_GET_SIZE(lengths), ndim = PyTuple_GET_SIZE(shape);
    if (address == 0 || inputs < 1 || inputs > MAX_INPUTS || ndim < 1 || ndim > 2) {
        PyErr_SetString(PyExc_ValueError, "make: a non-null address, 1 to 8 inputs and a 1-D or 2-D output");
        return NULL;
    }
    SingleCall *self = PyObject_New(SingleCall, &SingleCallType);
    if (self == NULL) return NULL;
    self->vectorcall = single_call;
    self->function = (void *)(uintptr_t)address;
    self->inputs = (int)inputs;
    self->packed = 0;
    for (Py_ssize_t k = 0; k < inputs; ++k) {
        self->lengths[k] = PyLong_AsSsize_t(PyTuple_GET_ITEM(lengths, k));
        if (self->lengths[k] <= 0 || self->lengths[k] > MAX_PACKED) self->packed = MAX_PACKED + 1;
        else self->packed += self->lengths[k];
    }
    self->scalar = scalar;
    self->out_ndim = (int)ndim;
    for (Py_ssize_t k = 0; k < ndim; ++k) self->out_dims[k] = PyLong_AsSsize_t(PyTuple_GET_ITEM(shape, k));
    Py_INCREF(owner);
    self->owner = owner;
    if (PyErr_Occurred() || self->packed <= 0 || self->packed > MAX_PACKED) {
        Py_DECREF(self);
        if (!PyErr_Occurred())
            PyErr_SetString(PyExc_ValueError, "make: input lengths must be positive, 4096 doubles in all at most");
        return NULL;
    }
    return (PyObject *)self;
}

static PyMethodDef methods[] = {
    {"make", make, METH_VARARGS, "make(owner, address, lengths, scalar, out_shape) -> SingleCall"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef definition = {PyModuleDef_HEAD_INIT, "irb140_single_call", NULL, -1, methods};

PyMODINIT_FUNC PyInit_irb140_single_call(void) {
    import_array();
    if (PyType_Ready(&SingleCallType) < 0) return NULL;
    PyObject *module = PyModule_Create(&definition);
    if (module == NULL) return NULL;
    if (PyModule_AddStringConstant(module, "identity", irb140_identity_text) < 0) {
        Py_DECREF(module);
        return NULL;
    }
    return module;
}
