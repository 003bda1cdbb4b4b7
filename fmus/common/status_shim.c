/*
 * FMI 2.0 co-simulation status shim in front of pythonfmu's binary.
 *
 * Why: pythonfmu 0.7.0 maps every Python exception to fmi2Fatal and releases the
 * Python instance, so an invalid parameter cannot be reported as fmi2Error and a
 * later fmi2FreeInstance touches freed objects. The project's Python base class
 * (fmi_support.LunarSlave) never raises out of an FMI call: it logs the message with
 * the status it deserves. This shim
 *   - on linux64, first makes sure the process has a Python to run the model in (the
 *     host's own, or one it finds, loads and initialises: python_embed.c), so that the
 *     FMUs run in hosts that are not Python with nothing set by hand;
 *   - loads pythonfmu's binary (pythonfmu-export.so / .dll next to this library),
 *   - always instantiates it with logging on and its own logger callback,
 *   - returns for each call the worst of the call's own status and the statuses
 *     logged during the call (so a logged error becomes fmi2Error, a logged warning
 *     fmi2Warning),
 *   - forwards messages to the host: warnings and worse always, others only when the
 *     host turned logging on,
 *   - treats a fatal status of the core (an escaped Python exception) as the loss of
 *     that one instance: fmi2Error now, fmi2Error for every later call, and no call
 *     into the released core instance, not even fmi2FreeInstance;
 *   - gives back the reference to the model module's globals that pythonfmu 0.7.0
 *     drops in every fmi2Instantiate (see balanceModuleGlobals), and releases its
 *     interpreter-state object before exit so that it is released once, not twice
 *     (see releaseCoreStateEarly);
 *   - answers fmi2GetReal and fmi2SetReal in stepping mode from a copy of the Real
 *     variables it shares with the Python model, without a call into Python, and calls
 *     the model's do_step itself, without pythonfmu's bridge, or the model's compiled
 *     step, without Python (see "Fast Real access" and "Compiled step" below).
 * The message text is forwarded as "%s" data, never as a format string.
 */
#ifdef _WIN32
#include <windows.h>
#else
#define _GNU_SOURCE
#include <dlfcn.h>
#include "python_embed.h"
#endif
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifdef _WIN32
#define CORE_FILE "pythonfmu-export.dll"
#define SEPARATORS "\\/"
typedef HMODULE Library;
static Library openCore(const char* path) {
    return LoadLibraryExA(path, NULL, LOAD_WITH_ALTERED_SEARCH_PATH);
}
static void* librarySymbol(Library library, const char* name) {
    return (void*)GetProcAddress(library, name);
}
static const char* loadError(void) {
    static char text[64];
    snprintf(text, sizeof(text), "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
/* The path of this library. */
static int ownPath(char* path, size_t size) {
    HMODULE self;
    if (!GetModuleHandleExA(GET_MODULE_HANDLE_EX_FLAG_FROM_ADDRESS |
                                GET_MODULE_HANDLE_EX_FLAG_UNCHANGED_REFCOUNT,
                            (LPCSTR)(void*)&ownPath, &self))
        return 0;
    DWORD n = GetModuleFileNameA(self, path, (DWORD)size);
    return n > 0 && n < size;
}
/* The Python API as pythonfmu's binary uses it (its python3.dll). */
static void* pythonSymbol(const char* name) {
    HMODULE python = GetModuleHandleA("python3.dll");
    return python ? (void*)GetProcAddress(python, name) : NULL;
}
#else
#define CORE_FILE "pythonfmu-export.so"
#define SEPARATORS "/"
typedef void* Library;
static Library openCore(const char* path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void* librarySymbol(Library library, const char* name) { return dlsym(library, name); }
static const char* loadError(void) {
    const char* why = dlerror();
    return why ? why : "missing library or symbol";
}
static int ownPath(char* path, size_t size) {
    Dl_info info;
    if (!dladdr((void*)&ownPath, &info) || !info.dli_fname) return 0;
    return snprintf(path, size, "%s", info.dli_fname) < (int)size;
}
static void* pythonSymbol(const char* name) { return dlsym(RTLD_DEFAULT, name); }
#endif

typedef struct {
    Library handle;
    fmi2InstantiateTYPE* instantiate;
    fmi2FreeInstanceTYPE* freeInstance;
    fmi2SetDebugLoggingTYPE* setDebugLogging;
    fmi2SetupExperimentTYPE* setupExperiment;
    fmi2EnterInitializationModeTYPE* enterInitializationMode;
    fmi2ExitInitializationModeTYPE* exitInitializationMode;
    fmi2TerminateTYPE* terminate;
    fmi2ResetTYPE* reset;
    fmi2GetRealTYPE* getReal;
    fmi2GetIntegerTYPE* getInteger;
    fmi2GetBooleanTYPE* getBoolean;
    fmi2GetStringTYPE* getString;
    fmi2SetRealTYPE* setReal;
    fmi2SetIntegerTYPE* setInteger;
    fmi2SetBooleanTYPE* setBoolean;
    fmi2SetStringTYPE* setString;
    fmi2GetFMUstateTYPE* getFMUstate;
    fmi2SetFMUstateTYPE* setFMUstate;
    fmi2FreeFMUstateTYPE* freeFMUstate;
    fmi2SerializedFMUstateSizeTYPE* serializedFMUstateSize;
    fmi2SerializeFMUstateTYPE* serializeFMUstate;
    fmi2DeSerializeFMUstateTYPE* deSerializeFMUstate;
    fmi2DoStepTYPE* doStep;
    fmi2GetRealStatusTYPE* getRealStatus;
} Core;

/*
 * Fast Real access. Through pythonfmu, every fmi2GetReal and fmi2SetReal builds Python
 * lists and calls the model's get_real / set_real: about 5 us of bridge and 2 to 12 us of
 * Python per call, 10 of the 15 calls a master makes per communication step. After
 * exitInitializationMode the Python model (fmi_support.LunarSlave) attaches a view of
 * its Real variables to its instance here (lunarFastAttach, called through ctypes during
 * that forwarded call): values[vr] mirrors the model's value of every Real variable, and
 * kinds[vr] says what this shim may do with it. Then
 *   - fmi2GetReal of readable references copies from values, unless the outputs are
 *     stale (an input they depend on was set since the last step or get: the model must
 *     recompute them, so the call goes to Python);
 *   - fmi2SetReal of inputs writes into values and marks them dirty (the model reads
 *     them back before it next runs) and, for inputs that outputs depend on, marks the
 *     outputs stale;
 *   - fmi2DoStep calls the model's do_step (the function and the model object it gave at
 *     attach, borrowed: pythonfmu holds the model until fmi2FreeInstance or fmi2Reset,
 *     after which this shim no longer calls it) under the GIL, as pythonfmu's bridge does;
 *     the model sends its log messages through lunarFastLog while it runs (for every call,
 *     also those forwarded to pythonfmu), so they reach the host and set the call's
 *     status as before, and this shim keeps the last successful time that
 *     fmi2GetRealStatus reports (pythonfmu's rule: t + h after a step that was done, t
 *     after a discarded one);
 *   - any other call, a reference that is not of the kind, or a disabled view (the model
 *     is not in stepping mode) goes to Python as before, which reports what is wrong.
 * The model keeps the mirror exact: it writes back every value a Python call changes.
 *
 * Compiled step. A model whose step is a compiled function (of its inputs, and of a
 * state it keeps in the function's context) also registers that function
 * (lunarFastNative): fmi2DoStep then calls it on the mirror, without Python at all, when
 * the model allows it (FAST_NATIVE, which the model clears while it is in an error state
 * or needs its Python step), the step size is finite and positive and every input is
 * finite and within its bounds. The function gets the values of its input references in
 * order and fills its results; it returns 0 when it has done the step, and then this shim
 * writes the results (and inputs to be echoed) into their outputs and marks them newer
 * than the model's own (FAST_AHEAD: the model reads them, and its state, back before it
 * next runs). Anything else it returns (a declined step, which must have changed
 * nothing), and every case the checks exclude, goes to the model's Python do_step, which
 * does the same step or reports, with its message, why it cannot: the compiled step never
 * logs.
 *
 * The results are the same numbers as through Python (tests/test_fast_access.py); with
 * LUNAR_FMU_FAST_ACCESS=0 in the environment the model does not attach.
 */
enum { FAST_ENABLED, FAST_DIRTY, FAST_STALE, FAST_NATIVE, FAST_AHEAD, FAST_FLAGS };
enum { KIND_READ = 1, KIND_WRITE = 2, KIND_FEED = 4 };

/* A model's compiled step: results from the inputs over a step of h, 0 when done (see
 * "Compiled step"). */
typedef int (*NativeStep)(void* context, const double* in, double* out, double h);

typedef struct {
    NativeStep step;     /* NULL: none registered */
    void* context;       /* the model's (borrowed): its constants, and its state if any */
    size_t nIn, nOut, nWritten, nChecked;
    unsigned* in;        /* value references of the inputs, in the function's order */
    unsigned* from;      /* written: buffer[from[j]] -> values[to[j]] */
    unsigned* to;
    unsigned* checked;   /* the model's inputs, with their bounds */
    double* low;
    double* high;
    double* buffer;      /* nIn inputs, then nOut results */
} Native;

typedef struct {
    size_t n;
    double* values;
    unsigned char* kinds;
    int flags[FAST_FLAGS];
    void* step;  /* the model's do_step function (a borrowed PyObject*) */
    void* model; /* the model object (borrowed) */
    Native native;
} Fast;

/* The Python C API the fast doStep uses, looked up once in the process's Python. */
typedef struct {
    int (*ensure)(void);
    void (*release)(int);
    void* (*callFunction)(void*, const char*, ...);
    int (*isTrue)(void*);
    void (*decRef)(void*);
    void (*clear)(void);
    int ready; /* 1: found; -1: missing (doStep is forwarded) */
} PythonApi;

static void freeNative(Native* n) {
    free(n->in);
    free(n->from);
    free(n->to);
    free(n->checked);
    free(n->low);
    free(n->high);
    free(n->buffer);
    memset(n, 0, sizeof(*n));
}

static void freeFast(Fast* f) {
    if (!f) return;
    freeNative(&f->native);
    free(f->values);
    free(f->kinds);
    free(f);
}

/* The model's directional derivatives (see fmi2GetDirectionalDerivative): dvUnknown
 * from the seed dvKnown; returns an fmi2Status. */
typedef int (*Directional)(const unsigned* unknowns, size_t nUnknown, const unsigned* knowns,
                           size_t nKnown, const double* seed, double* result);

typedef struct {
    fmi2Component core;
    Fast* fast;
    Directional directional; /* the model's, registered by lunarDirectional; NULL: none */
    fmi2CallbackFunctions host;
    fmi2CallbackFunctions mine;
    char* name;
    int hostLogging;
    int lost;
    fmi2Status worst;
    double lastSuccessfulTime; /* fmi2LastSuccessfulTime, NaN before the first step */
} Shim;

static Core core;
static PythonApi python;

/* The Python C API of the fast doStep; 0 where the process's Python lacks it. */
static int pythonApi(void) {
    if (!python.ready) {
        *(void**)&python.ensure = pythonSymbol("PyGILState_Ensure");
        *(void**)&python.release = pythonSymbol("PyGILState_Release");
        *(void**)&python.callFunction = pythonSymbol("PyObject_CallFunction");
        *(void**)&python.isTrue = pythonSymbol("PyObject_IsTrue");
        *(void**)&python.decRef = pythonSymbol("Py_DecRef");
        *(void**)&python.clear = pythonSymbol("PyErr_Clear");
        python.ready = python.ensure && python.release && python.callFunction &&
                       python.isTrue && python.decRef && python.clear ? 1 : -1;
    }
    return python.ready == 1;
}

/* The folders of this FMU: binaries/<platform>/ (this library's) and resources/. */
static char binaryFolder[PATH_MAX];
static char resourceFolder[PATH_MAX];

static int findFolders(void) {
    if (binaryFolder[0]) return 1;
    char path[PATH_MAX];
    if (!ownPath(path, sizeof(path))) return 0;
    char* end = path + strlen(path);
    int cut = 0; /* strip the file name, then <platform>/ and binaries/ */
    while (end > path && cut < 3) {
        --end;
        if (strchr(SEPARATORS, *end)) {
            *end = 0;
            if (++cut == 1) snprintf(binaryFolder, sizeof(binaryFolder), "%s", path);
        }
    }
    if (cut < 3) return 0;
    return snprintf(resourceFolder, sizeof(resourceFolder), "%s/resources", path) <
           (int)sizeof(resourceFolder);
}

#ifndef _WIN32
/*
 * pythonfmu 0.7.0 (linux64) releases its interpreter-state object twice at exit: the
 * global std::shared_ptr<PyState> is destroyed by its exit handler, and then the
 * library's destructor function (onLibraryUnload -> finalizePythonInterpreter) assigns
 * nullptr to that destroyed shared_ptr, which releases the control block a second time:
 * it decrements a counter inside freed memory (valgrind: "invalid read ... inside a block
 * of size 128 free'd" in finalizePythonInterpreter, allocated by createInstance). Where
 * the freed block lies in a malloc bin, that write breaks the bin's links, and a later
 * free at exit aborts ("free(): corrupted unsorted chunks", "corrupted double-linked
 * list", in libgfortran's close_units): every cold run of TerrainProfile in a C host, a
 * few percent of fmpy processes. Releasing it once, in the right order, is calling
 * finalizePythonInterpreter before the shared_ptr's exit handler runs: an exit handler
 * registered after the core is loaded runs before the core's own (they run in reverse
 * order of registration), and also when the host unloads this library. The second
 * release then finds an empty shared_ptr and does nothing. (On win64 the core's DllMain
 * runs before its static destructors, the right order already.)
 */
static void (*finalizeCore)(void);

static void releaseCoreState(void) { finalizeCore(); }

static void releaseCoreStateEarly(void) {
    *(void**)&finalizeCore = librarySymbol(core.handle, "finalizePythonInterpreter");
    if (finalizeCore) atexit(releaseCoreState);
}
#endif

static int loadCore(void) {
    if (core.handle) return 1;
    char path[PATH_MAX];
    if (snprintf(path, sizeof(path), "%s/%s", binaryFolder, CORE_FILE) >= (int)sizeof(path))
        return 0;
    core.handle = openCore(path);
    if (!core.handle) return 0;
#define LOAD(field, name) \
    core.field = (void*)librarySymbol(core.handle, name); if (!core.field) return 0;
    LOAD(instantiate, "fmi2Instantiate")
    LOAD(freeInstance, "fmi2FreeInstance")
    LOAD(setDebugLogging, "fmi2SetDebugLogging")
    LOAD(setupExperiment, "fmi2SetupExperiment")
    LOAD(enterInitializationMode, "fmi2EnterInitializationMode")
    LOAD(exitInitializationMode, "fmi2ExitInitializationMode")
    LOAD(terminate, "fmi2Terminate")
    LOAD(reset, "fmi2Reset")
    LOAD(getReal, "fmi2GetReal")
    LOAD(getInteger, "fmi2GetInteger")
    LOAD(getBoolean, "fmi2GetBoolean")
    LOAD(getString, "fmi2GetString")
    LOAD(setReal, "fmi2SetReal")
    LOAD(setInteger, "fmi2SetInteger")
    LOAD(setBoolean, "fmi2SetBoolean")
    LOAD(setString, "fmi2SetString")
    LOAD(getFMUstate, "fmi2GetFMUstate")
    LOAD(setFMUstate, "fmi2SetFMUstate")
    LOAD(freeFMUstate, "fmi2FreeFMUstate")
    LOAD(serializedFMUstateSize, "fmi2SerializedFMUstateSize")
    LOAD(serializeFMUstate, "fmi2SerializeFMUstate")
    LOAD(deSerializeFMUstate, "fmi2DeSerializeFMUstate")
    LOAD(doStep, "fmi2DoStep")
    LOAD(getRealStatus, "fmi2GetRealStatus")
#undef LOAD
#ifndef _WIN32
    releaseCoreStateEarly();
#endif
    return 1;
}

/* The instance whose call is being forwarded on this thread (for lunarFastAttach). */
static _Thread_local Shim* calling;

static void hostLog(Shim* s, fmi2Status status, const char* category, const char* message) {
    if (s->host.logger && (status >= fmi2Warning || s->hostLogging))
        s->host.logger(s->host.componentEnvironment, s->name, status,
                       category ? category : "", "%s", message);
}

static void coreLogger(fmi2ComponentEnvironment env, fmi2String instanceName, fmi2Status status,
                       fmi2String category, fmi2String message, ...) {
    (void)instanceName;
    Shim* s = (Shim*)env;
    if (status > s->worst) s->worst = status;
    hostLog(s, status, category, message);
}

/* Status of a finished call: the worst of what the core returned and what it logged. */
static fmi2Status finish(Shim* s, fmi2Status status) {
    calling = NULL;
    if (s->worst > status) status = s->worst;
    if (status == fmi2Fatal) {
        s->lost = 1;
        freeFast(s->fast); /* the Python model that kept it up to date is gone */
        s->fast = NULL;
        hostLog(s, fmi2Error, "logStatusError",
                "the Python model raised an exception and was released; this instance "
                "cannot be used any more");
        return fmi2Error;
    }
    return status;
}

#define BEGIN(c)                                                                      \
    Shim* s = (Shim*)(c);                                                             \
    if (!s) return fmi2Error;                                                         \
    if (s->lost) {                                                                    \
        hostLog(s, fmi2Error, "logStatusError", "instance was lost after an earlier error"); \
        return fmi2Error;                                                             \
    }                                                                                 \
    s->worst = fmi2OK;

/* The status of a call into the core, made with ``calling`` set: the model may call
 * lunarFastAttach and lunarFastLog during it. */
#define CORE(call) (calling = s, finish(s, (call)))
#define FORWARD(c, call) { BEGIN(c) return CORE(call); }

/*
 * pythonfmu 0.7.0's fmi2Instantiate (findClass in its PySlaveInstance.cpp) imports the
 * model module and then calls Py_DECREF on PyModule_GetDict(module), which is a borrowed
 * reference: every instantiation takes from the module's globals dict one reference that
 * nobody owns. Measured in a Python host: the dict's reference count minus the number of
 * objects referring to it drops by one per fmi2Instantiate. The dict is then freed while
 * the module and its functions still use it (at the latest while the interpreter shuts
 * down), and the freed memory is written to: the heap corruption behind the aborts at
 * process exit ("corrupted double-linked list" in a few percent of plain fmpy processes,
 * crashes of the Compliance Checker in Py_FinalizeEx). The shim gives that reference back
 * after each instantiation that imported the module (an import that failed leaves no
 * module, and findClass then dropped nothing). tests/test_embedding.py holds the balance.
 */
static void balanceModuleGlobals(void) {
    static char module[256];
    if (!module[0]) {
        char path[PATH_MAX];
        if (snprintf(path, sizeof(path), "%s/slavemodule.txt", resourceFolder) >=
            (int)sizeof(path))
            return;
        FILE* file = fopen(path, "r");
        if (!file) return;
        if (!fgets(module, sizeof(module), file)) module[0] = 0;
        fclose(file);
        module[strcspn(module, "\r\n")] = 0;
        if (!module[0]) return;
    }
    int (*ensure)(void) = (int (*)(void))pythonSymbol("PyGILState_Ensure");
    void (*release)(int) = (void (*)(int))pythonSymbol("PyGILState_Release");
    void* (*modules)(void) = (void* (*)(void))pythonSymbol("PyImport_GetModuleDict");
    void* (*item)(void*, const char*) =
        (void* (*)(void*, const char*))pythonSymbol("PyDict_GetItemString");
    void* (*globals)(void*) = (void* (*)(void*))pythonSymbol("PyModule_GetDict");
    void (*incref)(void*) = (void (*)(void*))pythonSymbol("Py_IncRef");
    void (*clear)(void) = (void (*)(void))pythonSymbol("PyErr_Clear");
    if (!ensure || !release || !modules || !item || !globals || !incref || !clear) return;
    int gil = ensure();
    void* loaded = item(modules(), module);
    void* dict = loaded ? globals(loaded) : NULL;
    if (dict) incref(dict);
    else clear();
    release(gil);
}

#ifndef _WIN32
/* Where embed_python reports to: the host's logger, for the instance being made. */
typedef struct {
    const fmi2CallbackFunctions* functions;
    fmi2String instanceName;
    fmi2Boolean loggingOn;
} EmbedSink;

static void embedLog(void* env, int status, const char* message) {
    EmbedSink* sink = (EmbedSink*)env;
    if (!sink->functions->logger || (status < fmi2Warning && !sink->loggingOn)) return;
    sink->functions->logger(sink->functions->componentEnvironment, sink->instanceName,
                            (fmi2Status)status, status >= fmi2Error ? "logStatusError" : "logAll",
                            "%s", message);
}
#endif

const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char* fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions* functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    if (!functions || !instanceName) return NULL;
    if (!findFolders()) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Fatal,
                              "logStatusFatal", "cannot locate the FMU's binaries folder");
        return NULL;
    }
#ifndef _WIN32
    EmbedSink sink = {functions, instanceName, loggingOn};
    if (!embed_python(resourceFolder, embedLog, &sink)) return NULL;
#endif
    if (!loadCore()) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, instanceName, fmi2Fatal,
                              "logStatusFatal", "cannot load %s: %s", CORE_FILE, loadError());
        return NULL;
    }
    Shim* s = (Shim*)calloc(1, sizeof(Shim));
    if (!s) return NULL;
    s->host = *functions;
    s->mine = *functions;
    s->mine.logger = coreLogger;
    s->mine.componentEnvironment = s;
    s->name = strdup(instanceName);
    s->hostLogging = loggingOn;
    s->worst = fmi2OK;
    s->lastSuccessfulTime = NAN;
    s->core = core.instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, &s->mine,
                               visible, fmi2True);
    balanceModuleGlobals();
    if (!s->core || s->worst >= fmi2Error) {
        if (s->core) core.freeInstance(s->core);
        free(s->name);
        free(s);
        return NULL;
    }
    return s;
}

void fmi2FreeInstance(fmi2Component c) {
    Shim* s = (Shim*)c;
    if (!s) return;
    if (!s->lost) core.freeInstance(s->core);
    freeFast(s->fast); /* after the Python model that viewed it */
    free(s->name);
    free(s);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories;
    (void)categories;
    Shim* s = (Shim*)c;
    if (!s) return fmi2Error;
    s->hostLogging = loggingOn;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined,
                               fmi2Real stopTime)
    FORWARD(c, core.setupExperiment(s->core, toleranceDefined, tolerance, startTime,
                                    stopTimeDefined, stopTime))

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
    FORWARD(c, core.enterInitializationMode(s->core))

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
    FORWARD(c, core.exitInitializationMode(s->core))

fmi2Status fmi2Terminate(fmi2Component c) FORWARD(c, core.terminate(s->core))

/* pythonfmu's reset replaces the Python model by a new one, which attaches anew at its
 * exitInitializationMode; until then every call goes to Python. */
fmi2Status fmi2Reset(fmi2Component c) {
    BEGIN(c)
    if (s->fast) s->fast->flags[FAST_ENABLED] = 0;
    s->directional = NULL; /* the model registers it again at fmi2EnterInitializationMode */
    return CORE(core.reset(s->core));
}

/* 1 when every reference is one the fast view holds, with all the kind bits of ``kind``;
 * ``feeds`` (if not NULL) is set to whether one of them is KIND_FEED. */
static int fastKinds(const Fast* f, const fmi2ValueReference vr[], size_t nvr,
                     unsigned char kind, int* feeds) {
    unsigned char any = 0;
    if (nvr && !vr) return 0;
    for (size_t i = 0; i < nvr; ++i) {
        if (vr[i] >= f->n || (f->kinds[vr[i]] & kind) != kind) return 0;
        any |= f->kinds[vr[i]];
    }
    if (feeds) *feeds = (any & KIND_FEED) != 0;
    return 1;
}

/* The instance's fast view when it may answer (see "Fast Real access"), else NULL. */
static Fast* fastView(fmi2Component c) {
    Shim* s = (Shim*)c;
    if (!s || s->lost || !s->fast || !s->fast->flags[FAST_ENABLED]) return NULL;
    return s->fast;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Fast* f = fastView(c);
    if (f && !f->flags[FAST_STALE] && (value || !nvr) && fastKinds(f, vr, nvr, KIND_READ, NULL)) {
        for (size_t i = 0; i < nvr; ++i) value[i] = f->values[vr[i]];
        return fmi2OK;
    }
    FORWARD(c, core.getReal(s->core, vr, nvr, value))
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) FORWARD(c, core.getInteger(s->core, vr, nvr, value))

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) FORWARD(c, core.getBoolean(s->core, vr, nvr, value))

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) FORWARD(c, core.getString(s->core, vr, nvr, value))

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Fast* f = fastView(c);
    int feeds = 0;
    if (f && (value || !nvr) && fastKinds(f, vr, nvr, KIND_READ | KIND_WRITE, &feeds)) {
        for (size_t i = 0; i < nvr; ++i) f->values[vr[i]] = value[i];
        f->flags[FAST_DIRTY] = 1;
        if (feeds) f->flags[FAST_STALE] = 1;
        return fmi2OK;
    }
    FORWARD(c, core.setReal(s->core, vr, nvr, value))
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
    FORWARD(c, core.setInteger(s->core, vr, nvr, value))

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
    FORWARD(c, core.setBoolean(s->core, vr, nvr, value))

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
    FORWARD(c, core.setString(s->core, vr, nvr, value))

/* FMI 2.0 (fmi2GetFMUstate): a *state that is not NULL is a state this instance returned
 * before, which the call may reuse. pythonfmu 0.7.0 always makes a new one, and the old
 * one was never freed (about 125 kB of WheelSoil's per call: a host that saves its state
 * in every step, as PyFMI's error-controlled master does, grew by 8 GB a minute). The
 * shim frees it first. */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate* state) {
    BEGIN(c)
    if (state && *state) {
        fmi2Status freed = CORE(core.freeFMUstate(s->core, state));
        if (freed > fmi2Warning) return freed;
        *state = NULL;
    }
    /* (the status so far stays in s->worst: a warning of the free is the call's too) */
    return CORE(core.getFMUstate(s->core, state));
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state)
    FORWARD(c, core.setFMUstate(s->core, state))

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate* state)
    FORWARD(c, core.freeFMUstate(s->core, state))

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t* size)
    FORWARD(c, core.serializedFMUstateSize(s->core, state, size))

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte serialized[],
                                 size_t size)
    FORWARD(c, core.serializeFMUstate(s->core, state, serialized, size))

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serialized[], size_t size,
                                   fmi2FMUstate* state)
    FORWARD(c, core.deSerializeFMUstate(s->core, serialized, size, state))

/*
 * fmi2GetDirectionalDerivative: pythonfmu 0.7.0 has none, so the Python model registers
 * a function of its own (lunarDirectional, a ctypes callback, which takes the GIL itself)
 * during fmi2EnterInitializationMode, and this shim calls it with the call's arguments.
 * The model logs its messages through lunarFastLog while it runs, as in any forwarded
 * call; the status is the worst of the function's and those logged. Before the model has
 * registered it (before initialization mode), or after fmi2Reset until it registers
 * again, the call is an fmi2Error that says so.
 */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    BEGIN(c)
    if (!s->directional) {
        hostLog(s, fmi2Error, "logStatusError",
                "fmi2GetDirectionalDerivative is available from fmi2EnterInitializationMode");
        return fmi2Error;
    }
    if ((nUnknown && (!vUnknown_ref || !dvUnknown)) || (nKnown && (!vKnown_ref || !dvKnown))) {
        hostLog(s, fmi2Error, "logStatusError",
                "fmi2GetDirectionalDerivative: a value reference or value array is NULL");
        return fmi2Error;
    }
    return CORE((fmi2Status)s->directional(vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown,
                                           dvUnknown));
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    BEGIN(c)
    hostLog(s, fmi2Error, "logStatusError", "fmi2SetRealInputDerivatives is not supported");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[]) {
    (void)vr; (void)nvr; (void)order; (void)value;
    BEGIN(c)
    hostLog(s, fmi2Error, "logStatusError", "fmi2GetRealOutputDerivatives is not supported");
    return fmi2Error;
}

/* The model's do_step(model, t, h) called here (see "Fast Real access"): fmi2OK when it
 * returned true, fmi2Discard when false, fmi2Error when it raised (it reports its own
 * errors by logging; only an interruption such as KeyboardInterrupt escapes it). */
static fmi2Status fastStep(Shim* s, fmi2Real t, fmi2Real h) {
    int gil = python.ensure();
    void* done = python.callFunction(s->fast->step, "Odd", s->fast->model, t, h);
    int ok = done ? python.isTrue(done) : -1;
    if (done) python.decRef(done);
    else python.clear();
    python.release(gil);
    if (ok < 0) {
        hostLog(s, fmi2Error, "logStatusError",
                "the model's do_step raised an exception (an interruption); the step is "
                "incomplete");
        return fmi2Error;
    }
    return ok ? fmi2OK : fmi2Discard;
}

/* The model's compiled step on the mirror (see "Compiled step"): 1 when it was done. */
static int nativeStep(Fast* f, fmi2Real h) {
    Native* n = &f->native;
    if (!n->step || !f->flags[FAST_NATIVE] || !(isfinite(h) && h > 0.0)) return 0;
    for (size_t i = 0; i < n->nChecked; ++i) {
        double v = f->values[n->checked[i]];
        if (!isfinite(v) || v < n->low[i] || v > n->high[i]) return 0;
    }
    for (size_t i = 0; i < n->nIn; ++i) n->buffer[i] = f->values[n->in[i]];
    if (n->step(n->context, n->buffer, n->buffer + n->nIn, h) != 0) return 0;
    for (size_t j = 0; j < n->nWritten; ++j) f->values[n->to[j]] = n->buffer[n->from[j]];
    f->flags[FAST_STALE] = 0; /* the outputs follow the inputs set */
    f->flags[FAST_AHEAD] = 1;
    return 1;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Fast* f = fastView(c);
    BEGIN(c)
    calling = s;
    fmi2Status status = f && nativeStep(f, communicationStepSize) ? fmi2OK
        : f && f->step && pythonApi()
        ? fastStep(s, currentCommunicationPoint, communicationStepSize)
        : core.doStep(s->core, currentCommunicationPoint, communicationStepSize,
                      noSetFMUStatePriorToCurrentPoint);
    if (status == fmi2OK) s->lastSuccessfulTime = currentCommunicationPoint + communicationStepSize;
    else if (status == fmi2Discard) s->lastSuccessfulTime = currentCommunicationPoint;
    return finish(s, status);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    BEGIN(c)
    hostLog(s, fmi2Error, "logStatusError", "fmi2CancelStep is not supported");
    return fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Status* value) {
    (void)kind; (void)value;
    BEGIN(c)
    hostLog(s, fmi2Discard, "logStatusDiscard", "fmi2GetStatus is not supported");
    return fmi2Discard;
}

/* fmi2LastSuccessfulTime is this shim's (fmi2DoStep keeps it: the fast doStep bypasses
 * pythonfmu's); other kinds go to pythonfmu, which refuses them. */
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real* value) {
    BEGIN(c)
    if (kind == fmi2LastSuccessfulTime && value) {
        *value = s->lastSuccessfulTime;
        return fmi2OK;
    }
    return CORE(core.getRealStatus(s->core, kind, value));
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Integer* value) {
    (void)kind; (void)value;
    BEGIN(c)
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Boolean* value) {
    (void)kind; (void)value;
    BEGIN(c)
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind kind, fmi2String* value) {
    (void)kind; (void)value;
    BEGIN(c)
    return fmi2Discard;
}

#ifdef _WIN32
#define SHIM_EXPORT __declspec(dllexport)
#else
#define SHIM_EXPORT __attribute__((visibility("default")))
#endif

/*
 * Called by the Python model (fmi_support.LunarSlave, through ctypes) from inside a call
 * this shim forwards for its instance: gives that instance a fast view of ``n`` Real
 * values with the given ``kinds`` (KIND_* per value reference), and the model's do_step
 * function ``step`` with the model object ``model`` for fmi2DoStep (both borrowed; NULL
 * step: fmi2DoStep goes to pythonfmu), and returns, through
 * ``values`` and ``flags``, the memory the model keeps up to date (n doubles, all zero;
 * FAST_FLAGS ints, all zero: disabled until the model enables it). Returns 0, and the
 * model goes on without one, when no call of this library's is being forwarded on this
 * thread (the model was loaded through another copy of the library) or memory is short.
 * The memory lives until fmi2FreeInstance or the next attach of the instance.
 */
SHIM_EXPORT int lunarFastAttach(size_t n, const unsigned char* kinds, void* step,
                                void* model, double** values, int** flags) {
    Shim* s = calling;
    if (!s || !kinds || !values || !flags) return 0;
    Fast* f = (Fast*)calloc(1, sizeof(Fast));
    if (f) {
        f->n = n;
        f->values = (double*)calloc(n ? n : 1, sizeof(double));
        f->kinds = (unsigned char*)malloc(n ? n : 1);
    }
    if (!f || !f->values || !f->kinds) {
        freeFast(f);
        return 0;
    }
    memcpy(f->kinds, kinds, n);
    f->step = step;
    f->model = model;
    freeFast(s->fast);
    s->fast = f;
    *values = f->values;
    *flags = f->flags;
    return 1;
}

/* A copy of ``count`` value references, each below ``limit``; NULL when one is not (or
 * memory is short). */
static unsigned* copyRefs(const unsigned* refs, size_t count, size_t limit) {
    unsigned* copy = (unsigned*)malloc((count ? count : 1) * sizeof(unsigned));
    for (size_t i = 0; copy && i < count; ++i) {
        if (refs[i] >= limit) {
            free(copy);
            return NULL;
        }
        copy[i] = refs[i];
    }
    return copy;
}

/*
 * Called by the Python model (through ctypes) from inside a call this shim forwards for
 * its instance, after lunarFastAttach: registers the model's compiled step (see
 * "Compiled step"), replacing one registered before; NULL ``step`` removes it.
 * ``step(context, in, out, h)`` gets the values of the ``nIn`` value references ``in`` and
 * the step size, and fills ``nOut`` results (a model with a state keeps it in
 * ``context``); the buffer of inputs then results is written, buffer[from[j]]
 * into the value reference to[j], for the ``nWritten`` pairs. ``low`` and ``high`` are the
 * bounds by value reference (n each; read for the inputs). ``context`` is borrowed: the
 * model keeps it alive while it is registered. Returns 0 (nothing registered) for a
 * reference outside the view, a buffer index outside the buffer, no call being forwarded
 * on this thread, or short memory.
 */
SHIM_EXPORT int lunarFastNative(void* step, void* context, size_t nIn, const unsigned* in,
                                size_t nOut, size_t nWritten, const unsigned* from,
                                const unsigned* to, const double* low, const double* high) {
    Shim* s = calling;
    if (!s || !s->fast) return 0;
    Fast* f = s->fast;
    freeNative(&f->native);
    if (!step) return 1;
    if ((nIn && !in) || (nWritten && (!from || !to)) || !low || !high) return 0;
    Native n = {0};
    for (size_t r = 0; r < f->n; ++r) n.nChecked += (f->kinds[r] & KIND_WRITE) != 0;
    n.in = copyRefs(in, nIn, f->n);
    n.from = copyRefs(from, nWritten, nIn + nOut);
    n.to = copyRefs(to, nWritten, f->n);
    n.checked = (unsigned*)malloc((n.nChecked ? n.nChecked : 1) * sizeof(unsigned));
    n.low = (double*)malloc((n.nChecked ? n.nChecked : 1) * sizeof(double));
    n.high = (double*)malloc((n.nChecked ? n.nChecked : 1) * sizeof(double));
    n.buffer = (double*)calloc(nIn + nOut ? nIn + nOut : 1, sizeof(double));
    if (!n.in || !n.from || !n.to || !n.checked || !n.low || !n.high || !n.buffer) {
        freeNative(&n);
        return 0;
    }
    size_t k = 0;
    for (size_t r = 0; r < f->n; ++r) {
        if (!(f->kinds[r] & KIND_WRITE)) continue;
        n.checked[k] = (unsigned)r;
        n.low[k] = low[r];
        n.high[k++] = high[r];
    }
    *(void**)&n.step = step;
    n.context = context;
    n.nIn = nIn;
    n.nOut = nOut;
    n.nWritten = nWritten;
    f->native = n;
    return 1;
}

/*
 * The model's log messages, sent by the model (fmi_support.LunarSlave.log, through
 * ctypes) while a call of its instance runs here: to the host as pythonfmu would forward
 * them, and into the call's status. Returns 0 when no call of this library's runs on this
 * thread (the model then leaves the message in pythonfmu's queue).
 */
/*
 * Called by the Python model (through ctypes) from inside a call this shim forwards for
 * its instance: registers its directional derivatives (see fmi2GetDirectionalDerivative),
 * replacing one registered before. Returns 0 when no call of this library's runs on this
 * thread.
 */
SHIM_EXPORT int lunarDirectional(Directional function) {
    Shim* s = calling;
    if (!s) return 0;
    s->directional = function;
    return 1;
}

SHIM_EXPORT int lunarFastLog(int status, const char* category, const char* message) {
    Shim* s = calling;
    if (!s || !message) return 0;
    coreLogger(s, s->name, (fmi2Status)status, category ? category : "", message);
    return 1;
}
