/*
 * A minimal FMI 2.0 co-simulation host in C, used by the tests to show that the project's
 * FMUs run in a host that is not Python.
 *
 * usage: fmu_host UNZIPPED_FMU_DIR MODEL_IDENTIFIER GUID STEPS STEP_SIZE
 *                 [NAME=VR:VALUE ...]        real parameters or inputs set before init
 *                 -- OUT_VR ...              real outputs printed after every step
 *
 * It loads binaries/linux64/<MODEL_IDENTIFIER>.so with dlopen, instantiates it with a logger
 * that prints to stderr, initialises it, steps it with fixed inputs and prints one line per
 * communication point: the time and the requested outputs, with 17 significant digits.
 * A pythonfmu FMU needs libpython in the process: run with
 * LD_PRELOAD=<libdir>/libpython3.11.so and PYTHONHOME=<prefix>.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s] %d %s: ", instance, (int)status, category);
    vfprintf(stderr, message, args);
    fprintf(stderr, "\n");
    va_end(args);
}

#define LOAD(type, name)                                                        \
    type name = (type)dlsym(library, #name);                                    \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

#define CHECK(call)                                                             \
    if ((call) > fmi2Warning) { fprintf(stderr, "%s failed\n", #call); return 3; }

int main(int argc, char **argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: %s DIR MODEL_IDENTIFIER GUID STEPS STEP_SIZE ...\n", argv[0]);
        return 1;
    }
    const char *dir = argv[1], *identifier = argv[2], *guid = argv[3];
    int steps = atoi(argv[4]);
    double h = atof(argv[5]);

    char path[4096], resources[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, identifier);
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }

    LOAD(fmi2InstantiateTYPE *, fmi2Instantiate)
    LOAD(fmi2SetupExperimentTYPE *, fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationModeTYPE *, fmi2EnterInitializationMode)
    LOAD(fmi2ExitInitializationModeTYPE *, fmi2ExitInitializationMode)
    LOAD(fmi2SetRealTYPE *, fmi2SetReal)
    LOAD(fmi2GetRealTYPE *, fmi2GetReal)
    LOAD(fmi2DoStepTYPE *, fmi2DoStep)
    LOAD(fmi2TerminateTYPE *, fmi2Terminate)
    LOAD(fmi2FreeInstanceTYPE *, fmi2FreeInstance)

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Component c = fmi2Instantiate("c_host", fmi2CoSimulation, guid, resources,
                                      &callbacks, fmi2False, fmi2True);
    if (!c) { fprintf(stderr, "fmi2Instantiate failed\n"); return 3; }

    int i = 6;
    CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0))
    CHECK(fmi2EnterInitializationMode(c))
    for (; i < argc && strcmp(argv[i], "--") != 0; i++) {
        char *colon = strchr(argv[i], ':');
        char *equals = strchr(argv[i], '=');
        if (!colon || !equals) { fprintf(stderr, "bad value %s\n", argv[i]); return 1; }
        fmi2ValueReference vr = (fmi2ValueReference)atol(equals + 1);
        fmi2Real value = atof(colon + 1);
        CHECK(fmi2SetReal(c, &vr, 1, &value))
    }
    CHECK(fmi2ExitInitializationMode(c))
    i++;  /* skip "--" */
    int n = argc - i;
    fmi2ValueReference *outputs = calloc((size_t)n, sizeof *outputs);
    fmi2Real *values = calloc((size_t)n, sizeof *values);
    for (int k = 0; k < n; k++) outputs[k] = (fmi2ValueReference)atol(argv[i + k]);

    for (int k = 0; k <= steps; k++) {
        if (k > 0) CHECK(fmi2DoStep(c, (k - 1) * h, h, fmi2True))
        CHECK(fmi2GetReal(c, outputs, (size_t)n, values))
        printf("%.17g", k * h);
        for (int j = 0; j < n; j++) printf(",%.17g", values[j]);
        printf("\n");
    }
    fmi2Terminate(c);
    fmi2FreeInstance(c);
    /* pythonfmu 0.7.0 releases its interpreter state twice at exit (static destructor, then
       its ELF destructor finalizePythonInterpreter): calling that function first, while the
       state is intact, leaves nothing for exit to release (orchestrator/core/pythonfmu_exit.py) */
    void (*finalize)(void) = (void (*)(void))dlsym(library, "finalizePythonInterpreter");
    if (finalize) finalize();
    free(outputs);
    free(values);
    return 0;
}
