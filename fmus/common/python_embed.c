/*
 * The embedded Python of the FMUs on linux64.
 *
 * pythonfmu's binary calls the CPython API but links against no libpython: inside a
 * Python host (fmpy, ecospy, libcosimpy) it uses the host's interpreter; in any other
 * host (the FMI Compliance Checker, the `ecos` command line, a C program) it cannot even
 * be loaded ("undefined symbol: _Py_NoneStruct") unless the user preloads libpython, and
 * then the interpreter sees neither a virtual environment's packages nor, with another
 * python3 first on PATH, its own standard library. This file does that work once per
 * process, before the shim loads pythonfmu's binary:
 *
 * 1. If the process already has an initialised Python (a Python host), it is used as it is.
 * 2. Otherwise candidates are tried in this order, and the first one whose version is the
 *    FMU's (major.minor, recorded at build time) and that can import the FMU's
 *    requirements is chosen:
 *      LUNAR_FMU_PYTHON   an explicit interpreter (when set, the only candidate),
 *      VIRTUAL_ENV        the active virtual environment's bin/python,
 *      CONDA_PREFIX       the active conda environment's bin/python,
 *      the interpreter the FMU was built with (resources/embedded_python.txt),
 *      python3.X, then python3, on PATH.
 *    Each candidate is asked (run once as a child process) for its version, its shared
 *    libpython and which of the requirements it lacks.
 * 3. The chosen interpreter's libpython is loaded with RTLD_GLOBAL (so that pythonfmu's
 *    binary, loaded next, resolves against it) and initialised with PyConfig as if that
 *    executable had been started: program_name is its path, so CPython's own path
 *    calculation finds its prefix, its standard library and, for a virtual environment,
 *    pyvenv.cfg and the environment's site-packages. PYTHONHOME and PYTHONPATH, when the
 *    user set them, keep their usual meaning. No signal handlers are installed (the host
 *    owns its signals).
 * 4. The interpreter is never finalised, as plug-in hosts of Python do: its lifetime is the
 *    process's. pythonfmu then finds Py_IsInitialized() true and does not start (or later
 *    finalise) an interpreter of its own from its helper thread at exit, which is where the
 *    exit crashes of non-Python hosts happened.
 *
 * When no candidate fits, embed_python reports each candidate and why it was refused,
 * and the one thing to do about it, so that fmi2Instantiate fails with that message
 * instead of a host writing a result of zeros.
 *
 * The Python API is used through function pointers looked up after libpython is loaded
 * (this library links against no libpython); Python.h is included for the PyConfig
 * layout of the FMU's Python version, which the build compiles against.
 */
#define _GNU_SOURCE
#include "python_embed.h"

#include <Python.h>
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

#define REPORT_SIZE 4096

/* What the build recorded (resources/embedded_python.txt, "key=value" lines). */
typedef struct {
    char version[16];           /* "3.11" */
    char executable[PATH_MAX];  /* sys.executable of the build */
    char modules[512];          /* space-separated top-level modules the FMU imports */
} Record;

/* What a candidate interpreter said about itself. */
typedef struct {
    char version[16];
    char libpython[PATH_MAX];
    char missing[512];
} Probe;

static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;
static int outcome;                 /* 0 not searched yet, 1 ready, -1 none fits */
static char summary[REPORT_SIZE];   /* the choice, or what was tried and the fix */

static void append(char* buffer, const char* format, ...) {
    size_t used = strlen(buffer);
    if (used + 1 >= REPORT_SIZE) return;
    va_list args;
    va_start(args, format);
    vsnprintf(buffer + used, REPORT_SIZE - used, format, args);
    va_end(args);
}

static void trim(char* text) {
    size_t n = strlen(text);
    while (n && (text[n - 1] == '\n' || text[n - 1] == '\r' || text[n - 1] == ' ')) text[--n] = 0;
}

static void copy(char* dest, size_t size, const char* src) {
    snprintf(dest, size, "%s", src ? src : "");
}

static int read_record(const char* resources, Record* record) {
    char path[PATH_MAX];
    snprintf(path, sizeof(path), "%s/embedded_python.txt", resources);
    FILE* file = fopen(path, "r");
    if (!file) return 0;
    char line[PATH_MAX + 64];
    while (fgets(line, sizeof(line), file)) {
        trim(line);
        char* value = strchr(line, '=');
        if (!value) continue;
        *value++ = 0;
        if (!strcmp(line, "version")) copy(record->version, sizeof(record->version), value);
        else if (!strcmp(line, "executable"))
            copy(record->executable, sizeof(record->executable), value);
        else if (!strcmp(line, "modules")) copy(record->modules, sizeof(record->modules), value);
    }
    fclose(file);
    return record->version[0] != 0;
}

/* Asks an interpreter for its version, its shared libpython and the requirements it
 * lacks: one line each. */
static const char PROBE_SCRIPT[] =
    "import importlib.util, os, sys, sysconfig\n"
    "v = sysconfig.get_config_var\n"
    "names = [v('INSTSONAME') or '', v('LDLIBRARY') or '']\n"
    "dirs = [v('LIBDIR') or '', os.path.join(v('LIBDIR') or '', v('MULTIARCH') or ''),\n"
    "        os.path.join(sys.base_prefix, 'lib')]\n"
    "lib = next((os.path.join(d, n) for n in names if '.so' in n for d in dirs\n"
    "            if os.path.isfile(os.path.join(d, n))), '')\n"
    "print('%d.%d' % sys.version_info[:2])\n"
    "print(lib)\n"
    "print(' '.join(m for m in sys.argv[1:] if importlib.util.find_spec(m) is None))\n";

static int run_probe(const char* python, const char* modules, Probe* probe, char* why,
                     size_t why_size) {
    char mods[sizeof(((Record*)0)->modules)];
    copy(mods, sizeof(mods), modules);
    char* argv[64] = {(char*)python, "-c", (char*)PROBE_SCRIPT};
    int argc = 3;
    for (char* m = strtok(mods, " "); m && argc < 63; m = strtok(NULL, " ")) argv[argc++] = m;
    argv[argc] = NULL;

    int fds[2];
    if (pipe(fds) != 0) {
        snprintf(why, why_size, "cannot create a pipe (%s)", strerror(errno));
        return 0;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[1]);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    pid_t pid;
    int spawned = posix_spawn(&pid, python, &actions, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    if (spawned != 0) {
        close(fds[0]);
        snprintf(why, why_size, "cannot be run (%s)", strerror(spawned));
        return 0;
    }
    char output[PATH_MAX + 1024] = "";
    size_t used = 0;
    ssize_t got;
    while (used + 1 < sizeof(output) &&
           (got = read(fds[0], output + used, sizeof(output) - 1 - used)) > 0)
        used += (size_t)got;
    output[used] = 0;
    close(fds[0]);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        snprintf(why, why_size, "failed to report its version");
        return 0;
    }
    char* lines[3] = {output, NULL, NULL};
    for (int i = 1; i < 3; i++) {
        char* end = lines[i - 1] ? strchr(lines[i - 1], '\n') : NULL;
        if (end) { *end = 0; lines[i] = end + 1; }
    }
    if (!lines[2]) {
        snprintf(why, why_size, "failed to report its version");
        return 0;
    }
    trim(lines[2]);
    copy(probe->version, sizeof(probe->version), lines[0]);
    copy(probe->libpython, sizeof(probe->libpython), lines[1]);
    copy(probe->missing, sizeof(probe->missing), lines[2]);
    return 1;
}

/* Python API entry points, looked up once libpython is in the process. */
typedef struct {
    int (*IsInitialized)(void);
    const char* (*GetVersion)(void);
    void (*ConfigInit)(PyConfig*);
    PyStatus (*ConfigSetBytes)(PyConfig*, wchar_t**, const char*);
    PyStatus (*InitializeFromConfig)(const PyConfig*);
    int (*StatusException)(PyStatus);
    void (*ConfigClear)(PyConfig*);
    PyThreadState* (*SaveThread)(void);
} Api;

static int load_api(void* handle, Api* api) {
#define FIND(field, name) if (!(*(void**)&api->field = dlsym(handle, name))) return 0;
    FIND(IsInitialized, "Py_IsInitialized")
    FIND(GetVersion, "Py_GetVersion")
    FIND(ConfigInit, "PyConfig_InitPythonConfig")
    FIND(ConfigSetBytes, "PyConfig_SetBytesString")
    FIND(InitializeFromConfig, "Py_InitializeFromConfig")
    FIND(StatusException, "PyStatus_Exception")
    FIND(ConfigClear, "PyConfig_Clear")
    FIND(SaveThread, "PyEval_SaveThread")
#undef FIND
    return 1;
}

/* "3.11.7 (main, ...)" -> "3.11" */
static void major_minor(const char* full, char* out, size_t size) {
    copy(out, size, full);
    char* dot = strchr(out, '.');
    if (dot) dot = strchr(dot + 1, '.');
    if (dot) *dot = 0;
    char* space = strchr(out, ' ');
    if (space) *space = 0;
}

/* Initialise the loaded libpython as the interpreter `python`; never finalised. */
static int start(const Api* api, const char* python, char* why, size_t why_size) {
    PyConfig config;
    api->ConfigInit(&config);
    config.install_signal_handlers = 0;
    config.parse_argv = 0;
    PyStatus status = api->ConfigSetBytes(&config, &config.program_name, python);
    if (!api->StatusException(status)) status = api->InitializeFromConfig(&config);
    api->ConfigClear(&config);
    if (api->StatusException(status)) {
        snprintf(why, why_size, "initialisation failed: %s",
                 status.err_msg ? status.err_msg : "unknown error");
        return 0;
    }
    api->SaveThread(); /* release the GIL: pythonfmu takes it per call, from any thread */
    return 1;
}

/* Try one candidate; returns 1 when it is now the process's Python. */
static int try_candidate(const char* source, const char* python, const Record* record,
                         int preloaded, char* report) {
    char why[PATH_MAX + 256];
    Probe probe = {{0}, {0}, {0}};
    if (!python || !*python) {
        append(report, "\n  %s: not set", source);
        return 0;
    }
    if (access(python, X_OK) != 0) {
        append(report, "\n  %s: %s does not exist", source, python);
        return 0;
    }
    if (!run_probe(python, record->modules, &probe, why, sizeof(why))) {
        append(report, "\n  %s: %s %s", source, python, why);
        return 0;
    }
    if (strcmp(probe.version, record->version) != 0) {
        append(report, "\n  %s: %s is Python %s, not %s", source, python, probe.version,
               record->version);
        return 0;
    }
    if (probe.missing[0]) {
        append(report, "\n  %s: %s cannot import %s", source, python, probe.missing);
        return 0;
    }
    void* handle = RTLD_DEFAULT; /* a preloaded libpython is in the global scope */
    if (!preloaded) {
        if (!probe.libpython[0]) {
            append(report, "\n  %s: %s has no shared libpython", source, python);
            return 0;
        }
        handle = dlopen(probe.libpython, RTLD_NOW | RTLD_GLOBAL);
        if (!handle) {
            append(report, "\n  %s: %s: cannot load %s (%s)", source, python, probe.libpython,
                   dlerror());
            return 0;
        }
    }
    Api api;
    if (!load_api(handle, &api)) {
        append(report, "\n  %s: %s: %s lacks the embedding API", source, python,
               probe.libpython);
        return 0;
    }
    if (!start(&api, python, why, sizeof(why))) {
        append(report, "\n  %s: %s: %s", source, python, why);
        return 0;
    }
    if (snprintf(summary, sizeof(summary), "embedded Python %s: %s (%s), libpython %s",
                 probe.version, python, source,
                 preloaded ? "preloaded by the host" : probe.libpython) >= (int)sizeof(summary))
        summary[sizeof(summary) - 2] = '.'; /* marks a cut message */
    return 1;
}

/* First executable `name` on PATH, into out; empty when there is none. */
static void on_path(const char* name, char* out, size_t size) {
    out[0] = 0;
    const char* path = getenv("PATH");
    if (!path) return;
    char dirs[8192];
    copy(dirs, sizeof(dirs), path);
    char* save = NULL;
    for (char* dir = strtok_r(dirs, ":", &save); dir; dir = strtok_r(NULL, ":", &save)) {
        snprintf(out, size, "%s/%s", *dir ? dir : ".", name);
        if (access(out, X_OK) == 0) return;
    }
    out[0] = 0;
}

static int search(const char* resources) {
    Record record = {{0}, {0}, {0}};
    if (!read_record(resources, &record)) {
        snprintf(summary, sizeof(summary),
                 "cannot read %s/embedded_python.txt (the FMU's Python version and "
                 "requirements); rebuild the FMU with `python -m cosim.build --force`",
                 resources);
        return 0;
    }
    /* A libpython already in the process: the host's (initialised) or preloaded. */
    int preloaded = 0;
    Api api;
    if (load_api(RTLD_DEFAULT, &api)) {
        char version[16];
        major_minor(api.GetVersion(), version, sizeof(version));
        if (api.IsInitialized()) {
            snprintf(summary, sizeof(summary), "embedded Python %s: the host process's own",
                     version);
            return 1;
        }
        if (strcmp(version, record.version) != 0) {
            snprintf(summary, sizeof(summary),
                     "the host preloaded libpython %s, but this FMU needs Python %s: "
                     "remove LD_PRELOAD", version, record.version);
            return 0;
        }
        preloaded = 1;
    }
    char report[REPORT_SIZE] = "";
    char path[PATH_MAX];
    const char* explicit = getenv("LUNAR_FMU_PYTHON");
    if (explicit && *explicit) {
        if (try_candidate("LUNAR_FMU_PYTHON", explicit, &record, preloaded, report)) return 1;
    } else {
        const char* prefixes[2][2] = {{"VIRTUAL_ENV", getenv("VIRTUAL_ENV")},
                                      {"CONDA_PREFIX", getenv("CONDA_PREFIX")}};
        for (int i = 0; i < 2; i++) {
            if (prefixes[i][1] && *prefixes[i][1]) {
                snprintf(path, sizeof(path), "%s/bin/python", prefixes[i][1]);
                if (try_candidate(prefixes[i][0], path, &record, preloaded, report)) return 1;
            } else {
                append(report, "\n  %s: not set", prefixes[i][0]);
            }
        }
        if (try_candidate("the interpreter the FMU was built with", record.executable, &record,
                          preloaded, report))
            return 1;
        char name[32];
        snprintf(name, sizeof(name), "python%s", record.version);
        const char* names[2] = {name, "python3"};
        for (int i = 0; i < 2; i++) {
            char source[64];
            snprintf(source, sizeof(source), "%s on PATH", names[i]);
            on_path(names[i], path, sizeof(path));
            if (!path[0]) append(report, "\n  %s: none", source);
            else if (try_candidate(source, path, &record, preloaded, report)) return 1;
        }
    }
    const char* with = record.modules[0] ? " with " : "";
    snprintf(summary, sizeof(summary),
             "no usable Python %s%s%s was found; tried:%s\n"
             "Fix: export LUNAR_FMU_PYTHON=<a Python %s executable%s%s>; to install the "
             "FMU's requirements into one: <that python> -m pip install -r %s/requirements.txt",
             record.version, with, record.modules, report, record.version, with,
             record.modules, resources);
    return 0;
}

int embed_python(const char* resources, EmbedLog log, void* env) {
    pthread_mutex_lock(&lock);
    if (!outcome) {
        outcome = search(resources) ? 1 : -1;
        /* Also on stderr, once: some hosts (the ecos command line) show FMU messages only
         * at debug level and carry on with the failed instances. */
        if (outcome < 0) fprintf(stderr, "FMU %s: %s\n", resources, summary);
    }
    int ready = outcome == 1;
    log(env, ready ? 0 /* fmi2OK */ : 3 /* fmi2Error */, summary);
    pthread_mutex_unlock(&lock);
    return ready;
}
