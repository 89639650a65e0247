/* The grading sandbox's guard: a C audit hook and a seccomp filter (module _irb140_guard).
 *
 * Built by irb140.exercises.sandbox (identity-checked like the package's other native code) and
 * installed by the sandbox's runner before the first line of a student's answer runs. A hook
 * added with PySys_AddAuditHook cannot be removed, its state lives in this file's statics, which
 * no Python code can reach (a hook written in Python can be switched off through its own frames),
 * and it applies to every interpreter of the process. It refuses:
 *   - importing the package's modules the exercise asks the student to write, and the modules that
 *     call C or start processes without an audit event (cffi, _posixsubprocess);
 *   - opening those modules' files (and their compiled copies), /proc/<pid>/mem and map_files;
 *   - running their code (a reload), or the package's generated numeric code;
 *   - unmarshalling anything but the library .pyc file the import just opened;
 *   - compiling anything but plain source text, and more of it than the grader reads;
 *   - every event of a list (processes, the garbage collector's object lists, code objects built
 *     by hand) and every ctypes event;
 * and it sends the grader, as frames on the channel, each forbidden use ({"seen": name}) and every
 * piece of source compiled that is not a library module's own file ({"compiled": text}).
 * The seccomp filter, for every thread of the process whatever Python does, makes new processes
 * impossible (fork, vfork, execve, execveat, a clone that is not a thread, x32 calls), and so are
 * executable memory (no machine code of the student's, say a library written to /tmp, can be
 * loaded: what the exercise needs is loaded before), memfd_create, openat relative to a folder's
 * descriptor (the "open" audit event does not name the folder), openat2 and open_by_handle_at.
 * The hook refuses a path that does not resolve (too long, a folder that is not there).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/sched.h>
#include <linux/seccomp.h>

extern const char irb140_identity_text[]; /* appended to this source by irb140.native */

typedef struct {
    char **items;
    Py_ssize_t count;
} strings;

static strings forbidden_modules, escape_modules, untouchable, reported, allowed_roots, denied_events;
static strings untouchable_folders, untouchable_stems;
static char generated[256];
static PyObject *plain_path_types = NULL; /* exact pathlib types whose str() is the path */
static int channel = -1;
static long long budget = 0;
static char last_pyc[PATH_MAX];
static int installed = 0;

static int copy_strings(PyObject *list, strings *out) {
    PyObject *sequence = PySequence_Fast(list, "expected a list of str");
    if (sequence == NULL)
        return -1;
    Py_ssize_t count = PySequence_Fast_GET_SIZE(sequence);
    out->items = calloc((size_t)count + 1, sizeof(char *));
    out->count = 0;
    for (Py_ssize_t k = 0; k < count; k++) {
        const char *text = PyUnicode_AsUTF8(PySequence_Fast_GET_ITEM(sequence, k));
        if (text == NULL) {
            Py_DECREF(sequence);
            return -1;
        }
        out->items[out->count++] = strdup(text);
    }
    Py_DECREF(sequence);
    return 0;
}

static int in_list(const strings *list, const char *text) {
    for (Py_ssize_t k = 0; k < list->count; k++)
        if (strcmp(list->items[k], text) == 0)
            return 1;
    return 0;
}

static int under(const strings *roots, const char *path) {
    for (Py_ssize_t k = 0; k < roots->count; k++) {
        size_t length = strlen(roots->items[k]);
        if (strncmp(path, roots->items[k], length) == 0 && (path[length] == '/' || path[length] == '\0'))
            return 1;
    }
    return 0;
}

static int module_matches(const strings *modules, const char *name) {
    for (Py_ssize_t k = 0; k < modules->count; k++) {
        size_t length = strlen(modules->items[k]);
        if (strncmp(name, modules->items[k], length) == 0 && (name[length] == '\0' || name[length] == '.'))
            return 1;
    }
    return 0;
}

/* one frame on the channel: {"key": "text"}, the text escaped for JSON */
static void send_frame(const char *key, const char *text, size_t length) {
    if (channel < 0)
        return;
    size_t room = 16 + strlen(key) + 6 * length;
    char *buffer = malloc(room + 4);
    if (buffer == NULL)
        return;
    char *out = buffer + 4;
    out += sprintf(out, "{\"%s\": \"", key);
    for (size_t k = 0; k < length; k++) {
        unsigned char c = (unsigned char)text[k];
        if (c == '"' || c == '\\') {
            *out++ = '\\';
            *out++ = (char)c;
        } else if (c < 0x20) {
            out += sprintf(out, "\\u%04x", c);
        } else {
            *out++ = (char)c;
        }
    }
    out += sprintf(out, "\"}");
    size_t size = (size_t)(out - (buffer + 4));
    buffer[0] = (char)((size >> 24) & 0xff);
    buffer[1] = (char)((size >> 16) & 0xff);
    buffer[2] = (char)((size >> 8) & 0xff);
    buffer[3] = (char)(size & 0xff);
    size_t left = size + 4;
    char *next = buffer;
    while (left > 0) {
        ssize_t written = write(channel, next, left);
        if (written <= 0) {
            if (written < 0 && errno == EINTR)
                continue;
            break;
        }
        next += written;
        left -= (size_t)written;
    }
    free(buffer);
}

static int refuse_seen(const char *what, PyObject *kind) {
    send_frame("seen", what, strlen(what));
    PyErr_Format(kind, "%s is not available in this graded exercise: it is the package's own code for what the "
                       "exercise asks you to write", what);
    return -1;
}

static int refuse(const char *message) {
    PyErr_SetString(PyExc_PermissionError, message);
    return -1;
}

/* a file's bytes (NULL when it cannot be read); *size its length */
static char *read_file(const char *path, size_t *size) {
    FILE *stream = fopen(path, "rb");
    if (stream == NULL)
        return NULL;
    size_t capacity = 1 << 16, length = 0;
    char *data = malloc(capacity);
    while (data != NULL) {
        size_t got = fread(data + length, 1, capacity - length, stream);
        length += got;
        if (got == 0)
            break;
        if (length == capacity) {
            if (capacity >= (size_t)64 << 20) {
                free(data);
                data = NULL;
                break;
            }
            char *bigger = realloc(data, capacity * 2);
            if (bigger == NULL) {
                free(data);
                data = NULL;
                break;
            }
            data = bigger;
            capacity *= 2;
        }
    }
    fclose(stream);
    *size = length;
    return data;
}

static const char *base_name(const char *path) {
    const char *slash = strrchr(path, '/');
    return slash ? slash + 1 : path;
}

/* whether a real path is a forbidden file, or a compiled copy of one (__pycache__/<stem>.*.pyc) */
static int untouchable_path(const char *real) {
    if (in_list(&untouchable, real))
        return 1;
    char folder[PATH_MAX];
    strncpy(folder, real, sizeof folder - 1);
    folder[sizeof folder - 1] = '\0';
    char *slash = strrchr(folder, '/');
    if (slash == NULL)
        return 0;
    *slash = '\0';
    const char *name = slash + 1;
    char *above = strrchr(folder, '/');
    if (above == NULL || strcmp(above + 1, "__pycache__") != 0)
        return 0;
    *above = '\0';
    if (!in_list(&untouchable_folders, folder))
        return 0;
    char stem[NAME_MAX + 1];
    strncpy(stem, name, sizeof stem - 1);
    stem[sizeof stem - 1] = '\0';
    char *dot = strchr(stem, '.');
    if (dot != NULL)
        *dot = '\0';
    return in_list(&untouchable_stems, stem);
}

/* the real path of a file that may not exist yet: its folder resolved, its name as given; 0 when
   the path cannot be resolved for another reason than a missing file (too long, a loop of links,
   a folder not searchable); a path whose folder is missing too is its own (the open fails anyway) */
static int resolve(const char *path, char *real) {
    if (realpath(path, real) != NULL)
        return 1;
    if (errno != ENOENT)
        return 0;
    char folder[PATH_MAX];
    if (strlen(path) >= sizeof folder)
        return 0;
    strcpy(folder, path);
    char *slash = strrchr(folder, '/');
    const char *name = slash ? slash + 1 : path;
    if (slash == folder)
        strcpy(folder, "/");
    else if (slash)
        *slash = '\0';
    else
        strcpy(folder, ".");
    char above[PATH_MAX];
    if (realpath(folder, above) == NULL) {
        if (errno != ENOENT || strlen(path) >= PATH_MAX)
            return 0;
        strcpy(real, path);
        return 1;
    }
    if (strlen(above) + 1 + strlen(name) >= PATH_MAX || strchr(name, '/') != NULL)
        return 0;
    snprintf(real, PATH_MAX, "%s/%s", strcmp(above, "/") == 0 ? "" : above, name);
    return 1;
}

static int on_import(PyObject *args) {
    PyObject *name = PyTuple_GET_SIZE(args) > 0 ? PyTuple_GET_ITEM(args, 0) : NULL;
    if (name == NULL || !PyUnicode_CheckExact(name))
        return refuse("graded code imports modules by their names (str)");
    const char *text = PyUnicode_AsUTF8(name);
    if (text == NULL)
        return -1;
    if (module_matches(&escape_modules, text)) {
        PyErr_Format(PyExc_PermissionError, "%s: graded code starts no process and calls no C directly", text);
        return -1;
    }
    if (module_matches(&forbidden_modules, text))
        return refuse_seen(text, PyExc_ImportError);
    return 0;
}

/* the path an "open" names, as text (NULL with no error set for a file descriptor) */
static PyObject *opened_path(PyObject *path) {
    if (path == NULL || PyLong_CheckExact(path))
        return NULL;
    if (PyUnicode_CheckExact(path)) {
        Py_INCREF(path);
        return path;
    }
    if (PyBytes_CheckExact(path))
        return PyUnicode_DecodeFSDefaultAndSize(PyBytes_AS_STRING(path), PyBytes_GET_SIZE(path));
    if (plain_path_types != NULL && PySequence_Contains(plain_path_types, (PyObject *)Py_TYPE(path)) == 1)
        return PyObject_Str(path);
    refuse("graded code opens files by their names (str or pathlib.Path)");
    return NULL;
}

static int on_open(PyObject *args) {
    PyObject *path = opened_path(PyTuple_GET_SIZE(args) > 0 ? PyTuple_GET_ITEM(args, 0) : NULL);
    if (path == NULL)
        return PyErr_Occurred() ? -1 : 0;
    const char *text = PyUnicode_AsUTF8(path);
    if (text == NULL) {
        Py_DECREF(path);
        return -1;
    }
    char real[PATH_MAX];
    int resolved = resolve(text, real);
    Py_DECREF(path);
    if (!resolved)
        return refuse("graded code opens files whose path resolves (a shorter path, without dangling links)");
    if (strncmp(real, "/proc/", 6) == 0 && (strstr(real, "/mem") != NULL || strstr(real, "/map_files") != NULL))
        return refuse("graded code does not open a process's memory");
    if (untouchable_path(real)) {
        if (in_list(&reported, real))
            return refuse_seen(base_name(real), PyExc_PermissionError);
        PyErr_Format(PyExc_PermissionError, "%s is not readable in this graded exercise", base_name(real));
        return -1;
    }
    size_t length = strlen(real);
    if (length > 4 && strcmp(real + length - 4, ".pyc") == 0 && under(&allowed_roots, real)) {
        strncpy(last_pyc, real, sizeof last_pyc - 1);
        last_pyc[sizeof last_pyc - 1] = '\0';
    }
    return 0;
}

static int on_exec(PyObject *args) {
    PyObject *code = PyTuple_GET_SIZE(args) > 0 ? PyTuple_GET_ITEM(args, 0) : NULL;
    if (code == NULL || !PyCode_Check(code))
        return 0;
    PyObject *name = PyObject_GetAttrString(code, "co_filename");
    if (name == NULL)
        return -1;
    const char *text = PyUnicode_Check(name) ? PyUnicode_AsUTF8(name) : NULL;
    int result = 0;
    if (text != NULL) {
        char real[PATH_MAX];
        if (generated[0] != '\0' && strncmp(text, generated, strlen(generated)) == 0)
            result = refuse_seen(text, PyExc_PermissionError);
        else if (realpath(text, real) != NULL && in_list(&untouchable, real))
            result = refuse_seen(base_name(real), PyExc_PermissionError);
    }
    Py_DECREF(name);
    return result;
}

static int on_marshal(PyObject *args) {
    PyObject *data = PyTuple_GET_SIZE(args) > 0 ? PyTuple_GET_ITEM(args, 0) : NULL;
    char path[PATH_MAX];
    strcpy(path, last_pyc);
    last_pyc[0] = '\0';
    if (data == NULL || path[0] == '\0' || !under(&allowed_roots, path) ||
        !(PyBytes_CheckExact(data) || PyByteArray_CheckExact(data)))
        return refuse("marshal.loads is not available to graded code");
    const char *bytes = PyBytes_CheckExact(data) ? PyBytes_AS_STRING(data) : PyByteArray_AS_STRING(data);
    Py_ssize_t size = PyBytes_CheckExact(data) ? PyBytes_GET_SIZE(data) : PyByteArray_GET_SIZE(data);
    size_t length = 0;
    char *file = read_file(path, &length);
    int same = file != NULL && length >= 16 && (Py_ssize_t)(length - 16) == size && memcmp(file + 16, bytes, (size_t)size) == 0;
    free(file);
    return same ? 0 : refuse("marshal.loads is not available to graded code");
}

/* the encoding a source's bytes declare (PEP 263: a coding cookie on one of its first two lines, or a
   UTF-8 mark), lower case; "utf-8" when none is declared */
static void declared_encoding(const char *text, size_t length, char *name, size_t room) {
    snprintf(name, room, "utf-8");
    if (length >= 3 && memcmp(text, "\xef\xbb\xbf", 3) == 0)
        return;
    size_t start = 0;
    for (int line = 0; line < 2 && start < length; line++) {
        const char *end = memchr(text + start, '\n', length - start);
        size_t size = end ? (size_t)(end - (text + start)) : length - start;
        const char *hash = memchr(text + start, '#', size);
        if (hash != NULL) {
            const char *found = NULL;
            for (const char *at = hash; at + 6 < text + start + size; at++)
                if (memcmp(at, "coding", 6) == 0 && (at[6] == ':' || at[6] == '=')) {
                    found = at + 7;
                    break;
                }
            if (found != NULL) {
                while (found < text + start + size && (*found == ' ' || *found == '\t'))
                    found++;
                size_t k = 0;
                while (found < text + start + size && k + 1 < room &&
                       (isalnum((unsigned char)*found) || *found == '-' || *found == '_' || *found == '.'))
                    name[k++] = (char)tolower((unsigned char)*found++);
                name[k] = '\0';
                return;
            }
        }
        start += size + 1;
    }
}

static int plain_encoding(const char *name) {
    static const char *plain[] = {"utf-8", "utf8", "utf_8", "ascii", "us-ascii", "latin-1", "latin1", "latin_1",
                                  "iso-8859-1", "iso8859-1", "iso_8859_1", "iso-latin-1", NULL};
    for (int k = 0; plain[k] != NULL; k++)
        if (strcmp(name, plain[k]) == 0)
            return 1;
    return 0;
}

static int on_compile(PyObject *args) {
    PyObject *source = PyTuple_GET_SIZE(args) > 0 ? PyTuple_GET_ITEM(args, 0) : NULL;
    PyObject *filename = PyTuple_GET_SIZE(args) > 1 ? PyTuple_GET_ITEM(args, 1) : NULL;
    PyObject *encoded;
    if (source != NULL && PyUnicode_CheckExact(source))
        encoded = PyUnicode_AsEncodedString(source, "utf-8", "replace");
    else if (source != NULL && (PyBytes_CheckExact(source) || PyByteArray_CheckExact(source))) {
        const char *raw = PyBytes_CheckExact(source) ? PyBytes_AS_STRING(source) : PyByteArray_AS_STRING(source);
        Py_ssize_t size = PyBytes_CheckExact(source) ? PyBytes_GET_SIZE(source) : PyByteArray_GET_SIZE(source);
        char name[64];
        declared_encoding(raw, (size_t)size, name, sizeof name);
        if (!plain_encoding(name))
            return refuse("graded code compiles source in UTF-8, ASCII or Latin-1 only");
        if (strstr(name, "latin") != NULL || strstr(name, "8859") != NULL) { /* sent as UTF-8 like the rest */
            PyObject *text = PyUnicode_DecodeLatin1(raw, size, "replace");
            encoded = text ? PyUnicode_AsEncodedString(text, "utf-8", "replace") : NULL;
            Py_XDECREF(text);
        } else {
            PyObject *text = PyUnicode_DecodeUTF8(raw, size, "replace");
            encoded = text ? PyUnicode_AsEncodedString(text, "utf-8", "replace") : NULL;
            Py_XDECREF(text);
        }
    } else
        return refuse("graded code compiles source text only (str or bytes)");
    if (encoded == NULL)
        return -1;
    const char *text = PyBytes_AS_STRING(encoded);
    size_t length = (size_t)PyBytes_GET_SIZE(encoded);
    if (filename != NULL && PyUnicode_CheckExact(filename)) {
        const char *name = PyUnicode_AsUTF8(filename);
        char real[PATH_MAX];
        if (name != NULL && realpath(name, real) != NULL && under(&allowed_roots, real)) {
            size_t size = 0;
            char *file = read_file(real, &size);
            int own = file != NULL && size == length && memcmp(file, text, length) == 0;
            free(file);
            if (own) { /* a library module compiled from its own file */
                Py_DECREF(encoded);
                return 0;
            }
        }
        PyErr_Clear();
    }
    if (channel >= 0) {
        if ((long long)length > budget) { /* all of it reaches the grader, or none of it compiles */
            Py_DECREF(encoded);
            return refuse("graded code compiled more source than the check reads");
        }
        budget -= (long long)length;
        send_frame("compiled", text, length);
    }
    Py_DECREF(encoded);
    return 0;
}

static int hook(const char *event, PyObject *args, void *data) {
    (void)data;
    if (!installed || !PyTuple_Check(args))
        return 0;
    if (strcmp(event, "import") == 0)
        return on_import(args);
    if (strcmp(event, "open") == 0)
        return on_open(args);
    if (strcmp(event, "exec") == 0)
        return on_exec(args);
    if (strcmp(event, "marshal.loads") == 0)
        return on_marshal(args);
    if (strcmp(event, "compile") == 0)
        return on_compile(args);
    if (strncmp(event, "ctypes.", 7) == 0 || in_list(&denied_events, event)) {
        PyErr_Format(PyExc_PermissionError, "%s is not available to graded code", event);
        return -1;
    }
    return 0;
}

/* no new process: fork, vfork, execve, execveat and clone without CLONE_THREAD fail with EPERM,
   clone3 with ENOSYS (so that threads fall back to clone); 1 when installed, 0 where this processor
   is not known */
static int no_processes(void) {
#if defined(__x86_64__)
    const unsigned int arch = AUDIT_ARCH_X86_64;
#elif defined(__aarch64__)
    const unsigned int arch = AUDIT_ARCH_AARCH64;
#else
    return 0;
#endif
#if defined(__x86_64__) || defined(__aarch64__)
    struct sock_filter program[64];
    unsigned short length = 0;
#define STATEMENT(code, k) (program[length++] = (struct sock_filter)BPF_STMT(code, k))
#define JUMP(code, k, yes, no) (program[length++] = (struct sock_filter)BPF_JUMP(code, k, yes, no))
#define DENY(number) do { JUMP(BPF_JMP | BPF_JEQ | BPF_K, number, 0, 1); \
        STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | EPERM); } while (0)
    STATEMENT(BPF_LD | BPF_W | BPF_ABS, offsetof(struct seccomp_data, arch));
    JUMP(BPF_JMP | BPF_JEQ | BPF_K, arch, 1, 0);
    STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | EPERM);
    STATEMENT(BPF_LD | BPF_W | BPF_ABS, offsetof(struct seccomp_data, nr));
#if defined(__x86_64__)
    JUMP(BPF_JMP | BPF_JSET | BPF_K, 0x40000000, 0, 1); /* an x32 system call */
    STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | EPERM);
#endif
#ifdef __NR_fork
    DENY(__NR_fork);
#endif
#ifdef __NR_vfork
    DENY(__NR_vfork);
#endif
    DENY(__NR_execve);
    DENY(__NR_execveat);
#ifdef __NR_openat2
    DENY(__NR_openat2);
#endif
    DENY(__NR_open_by_handle_at);
    DENY(__NR_memfd_create);
    /* openat relative to a folder's descriptor: the audit event does not say which folder */
    JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_openat, 0, 4);
    STATEMENT(BPF_LD | BPF_W | BPF_ABS, offsetof(struct seccomp_data, args[0]));
    JUMP(BPF_JMP | BPF_JEQ | BPF_K, (unsigned int)AT_FDCWD, 1, 0);
    STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | EPERM);
    STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
    /* no memory made executable once installed: no machine code of the student's (a library written
       to /tmp) can be loaded */
#ifdef __NR_mmap
    JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_mmap, 0, 4);
    STATEMENT(BPF_LD | BPF_W | BPF_ABS, offsetof(struct seccomp_data, args[2]));
    JUMP(BPF_JMP | BPF_JSET | BPF_K, PROT_EXEC, 0, 1);
    STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | EPERM);
    STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
#endif
    JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_mprotect, 1, 0);
    JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_pkey_mprotect, 0, 4);
    STATEMENT(BPF_LD | BPF_W | BPF_ABS, offsetof(struct seccomp_data, args[2]));
    JUMP(BPF_JMP | BPF_JSET | BPF_K, PROT_EXEC, 0, 1);
    STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | EPERM);
    STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
    STATEMENT(BPF_LD | BPF_W | BPF_ABS, offsetof(struct seccomp_data, nr));
#ifdef __NR_clone3
    JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_clone3, 0, 1);
    STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | ENOSYS);
#endif
    JUMP(BPF_JMP | BPF_JEQ | BPF_K, __NR_clone, 0, 3);
    STATEMENT(BPF_LD | BPF_W | BPF_ABS, offsetof(struct seccomp_data, args[0]));
    JUMP(BPF_JMP | BPF_JSET | BPF_K, CLONE_THREAD, 1, 0);
    STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ERRNO | EPERM);
    STATEMENT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
    struct sock_fprog filter = {length, program};
    if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0)
        return -1;
    if (syscall(SYS_seccomp, SECCOMP_SET_MODE_FILTER, SECCOMP_FILTER_FLAG_TSYNC, &filter) != 0)
        return -1;
    return 1;
#endif
}

static int split_untouchable(void) {
    untouchable_folders.items = calloc((size_t)untouchable.count + 1, sizeof(char *));
    untouchable_stems.items = calloc((size_t)untouchable.count + 1, sizeof(char *));
    for (Py_ssize_t k = 0; k < untouchable.count; k++) {
        char *folder = strdup(untouchable.items[k]);
        char *slash = strrchr(folder, '/');
        char *stem = strdup(slash ? slash + 1 : folder);
        if (slash)
            *slash = '\0';
        char *dot = strchr(stem, '.');
        if (dot)
            *dot = '\0';
        untouchable_folders.items[untouchable_folders.count++] = folder;
        untouchable_stems.items[untouchable_stems.count++] = stem;
    }
    return 0;
}

static PyObject *install(PyObject *self, PyObject *args, PyObject *keywords) {
    (void)self;
    static char *names[] = {"forbidden_modules", "escape_modules", "untouchable", "reported", "allowed_roots",
                            "denied_events", "generated", "plain_path_types", "channel", "budget", "seccomp", NULL};
    PyObject *modules, *escapes, *files, *seen, *roots, *events, *paths;
    const char *marker;
    long long bytes;
    int fd, filter;
    if (installed) {
        PyErr_SetString(PyExc_RuntimeError, "the guard is installed already");
        return NULL;
    }
    if (!PyArg_ParseTupleAndKeywords(args, keywords, "OOOOOOsOiLp", names, &modules, &escapes, &files, &seen, &roots,
                                     &events, &marker, &paths, &fd, &bytes, &filter))
        return NULL;
    if (copy_strings(modules, &forbidden_modules) || copy_strings(escapes, &escape_modules) ||
        copy_strings(files, &untouchable) || copy_strings(seen, &reported) || copy_strings(roots, &allowed_roots) ||
        copy_strings(events, &denied_events) || split_untouchable())
        return NULL;
    strncpy(generated, marker, sizeof generated - 1);
    plain_path_types = PySequence_Tuple(paths);
    if (plain_path_types == NULL)
        return NULL;
    channel = fd;
    budget = bytes;
    int processes = filter ? no_processes() : 0;
    if (processes < 0) {
        PyErr_SetFromErrno(PyExc_OSError);
        return NULL;
    }
    if (PySys_AddAuditHook(hook, NULL) != 0)
        return NULL;
    installed = 1;
    return PyBool_FromLong(processes == 1);
}

static PyMethodDef methods[] = {
    {"install", (PyCFunction)(void (*)(void))install, METH_VARARGS | METH_KEYWORDS,
     "Install the guard (once per process); returns whether the seccomp filter is on."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_irb140_guard", NULL, -1, methods};

PyMODINIT_FUNC PyInit__irb140_guard(void) {
    PyObject *created = PyModule_Create(&module);
    if (created != NULL && PyModule_AddStringConstant(created, "identity", irb140_identity_text) != 0) {
        Py_DECREF(created);
        return NULL;
    }
    return created;
}
