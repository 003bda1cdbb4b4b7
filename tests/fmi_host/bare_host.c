/*
 * A minimal FMI 2.0 co-simulation host in C, for tests/test_embedding.py: what a host
 * that is not Python (the FMI Compliance Checker, the ecos command line) does, and
 * nothing more. It links against no libpython.
 *
 *   bare_host FMU_DIR MODEL_ID GUID STOP STEP VR [VR ...]
 *
 * FMU_DIR is an unzipped FMU. It dlopens binaries/linux64/MODEL_ID.so, instantiates
 * with logging on, runs setupExperiment/enter/exit initialization, steps from 0 to STOP
 * through the points k STEP (as fmpy's simulate_fmu does), or, where STEP is @FILE,
 * through the step sizes that FILE lists (one per line, in order; the time a running
 * sum t += h, as hosts such as OMSimulator add it up), reads the Real value references
 * VR after initialization and after every step, then terminates and frees the instance and returns from main (exit handlers,
 * static destructors and all). Output: a CSV on stdout ("time,<vr>,..."), the FMU's
 * log on stderr ("[status] instance: message"). Exit status 0 on success, 1 when a
 * call fails (its status is printed), 2 for bad arguments.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static const char* STATUS[] = {"ok", "warning", "discard", "error", "fatal", "pending"};

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    (void)category;
    char text[8192];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof(text), message, args);
    va_end(args);
    fprintf(stderr, "[%s] %s: %s\n", status <= fmi2Pending ? STATUS[status] : "?",
            instance ? instance : "", text);
}

static void* symbol(void* library, const char* name) {
    void* f = dlsym(library, name);
    if (!f) {
        fprintf(stderr, "bare_host: %s missing\n", name);
        exit(1);
    }
    return f;
}

static int failed(const char* call, fmi2Status status) {
    if (status <= fmi2Warning) return 0;
    fprintf(stderr, "bare_host: %s returned %s\n", call, STATUS[status]);
    return 1;
}

static void row(double t, fmi2Real* values, size_t n) {
    printf("%.17g", t);
    for (size_t i = 0; i < n; i++) printf(",%.17g", values[i]);
    printf("\n");
}

int main(int argc, char** argv) {
    if (argc < 7) {
        fprintf(stderr, "usage: bare_host FMU_DIR MODEL_ID GUID STOP STEP VR [VR ...]\n");
        return 2;
    }
    const char* dir = argv[1];
    const char* model = argv[2];
    const char* guid = argv[3];
    double stop = atof(argv[4]), step = 0.0;
    FILE* steps = NULL; /* the step sizes, where STEP is @FILE */
    if (argv[5][0] == '@') {
        steps = fopen(argv[5] + 1, "r");
        if (!steps) {
            fprintf(stderr, "bare_host: cannot read the step sizes in %s\n", argv[5] + 1);
            return 2;
        }
    } else {
        step = atof(argv[5]);
    }
    size_t n = (size_t)(argc - 6);
    fmi2ValueReference* vr = calloc(n, sizeof(*vr));
    fmi2Real* values = calloc(n, sizeof(*values));
    for (size_t i = 0; i < n; i++) vr[i] = (fmi2ValueReference)strtoul(argv[6 + i], NULL, 10);

    char path[4096], resources[4200];
    snprintf(path, sizeof(path), "%s/binaries/linux64/%s.so", dir, model);
    snprintf(resources, sizeof(resources), "file://%s/resources", dir);
    void* library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) {
        fprintf(stderr, "bare_host: cannot load %s: %s\n", path, dlerror());
        return 1;
    }
    fmi2InstantiateTYPE* instantiate = symbol(library, "fmi2Instantiate");
    fmi2SetupExperimentTYPE* setup = symbol(library, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE* enter = symbol(library, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE* leave = symbol(library, "fmi2ExitInitializationMode");
    fmi2DoStepTYPE* doStep = symbol(library, "fmi2DoStep");
    fmi2GetRealTYPE* getReal = symbol(library, "fmi2GetReal");
    fmi2TerminateTYPE* terminate = symbol(library, "fmi2Terminate");
    fmi2FreeInstanceTYPE* freeInstance = symbol(library, "fmi2FreeInstance");

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("bare", fmi2CoSimulation, guid, resources, &callbacks,
                                  fmi2False, fmi2True);
    if (!c) {
        fprintf(stderr, "bare_host: fmi2Instantiate returned NULL\n");
        return 1;
    }
    int bad = failed("fmi2SetupExperiment", setup(c, fmi2False, 0.0, 0.0, fmi2True, stop)) ||
              failed("fmi2EnterInitializationMode", enter(c)) ||
              failed("fmi2ExitInitializationMode", leave(c)) ||
              failed("fmi2GetReal", getReal(c, vr, n, values));
    printf("time");
    for (size_t i = 0; i < n; i++) printf(",%u", vr[i]);
    printf("\n");
    double t = 0.0;
    if (!bad) row(t, values, n);
    double h;
    for (long k = 0; !bad && (steps ? fscanf(steps, "%lf", &h) == 1 : t + 0.5 * step < stop);
         k++) {
        /* communication points as fmpy makes them, or the listed steps as they are, the
           time their running sum */
        double next = steps ? t + h : (double)(k + 1) * step;
        bad = failed("fmi2DoStep", doStep(c, t, steps ? h : next - t, fmi2True));
        t = next;
        if (!bad) bad = failed("fmi2GetReal", getReal(c, vr, n, values));
        if (!bad) row(t, values, n);
    }
    if (steps) fclose(steps);
    if (!bad) bad = failed("fmi2Terminate", terminate(c));
    freeInstance(c);
    free(vr);
    free(values);
    fflush(stdout);
    return bad;
}
