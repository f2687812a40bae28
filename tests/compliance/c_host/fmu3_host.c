/*
 * A minimal FMI 3.0 co-simulation host in C, used by the tests to show that the project's
 * FMI 3.0 FMUs run in a host that is not Python (the FMI 3.0 twin of fmu_host.c).
 *
 * usage: fmu3_host UNZIPPED_FMU_DIR MODEL_IDENTIFIER INSTANTIATION_TOKEN STEPS STEP_SIZE
 *                  [NAME=VR:VALUE ...]        Float64 parameters or inputs set before init
 *                  -- OUT_VR ...              Float64 outputs printed after every step
 *
 * It loads binaries/x86_64-linux/<MODEL_IDENTIFIER>.so with dlopen, instantiates it for
 * co-simulation without event mode, with a logger that prints to stderr, initialises it at
 * t = 0, steps it with fixed inputs and prints one line per communication point: the time
 * and the requested outputs, with 17 significant digits.
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

static void log_message(fmi3InstanceEnvironment environment, fmi3Status status,
                        fmi3String category, fmi3String message)
{
    (void)environment;
    fprintf(stderr, "%d %s: %s\n", (int)status, category, message);
}

#define LOAD(type, name)                                                        \
    type name = (type)dlsym(library, #name);                                    \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

#define CHECK(call)                                                             \
    if ((call) > fmi3Warning) { fprintf(stderr, "%s failed\n", #call); return 3; }

int main(int argc, char **argv)
{
    if (argc < 6) {
        fprintf(stderr, "usage: %s DIR MODEL_IDENTIFIER TOKEN STEPS STEP_SIZE ...\n", argv[0]);
        return 1;
    }
    const char *dir = argv[1], *identifier = argv[2], *token = argv[3];
    int steps = atoi(argv[4]);
    double h = atof(argv[5]);

    char path[4096], resources[4096];
    snprintf(path, sizeof path, "%s/binaries/x86_64-linux/%s.so", dir, identifier);
    snprintf(resources, sizeof resources, "%s/resources/", dir);
    void *library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!library) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }

    LOAD(fmi3InstantiateCoSimulationTYPE *, fmi3InstantiateCoSimulation)
    LOAD(fmi3EnterInitializationModeTYPE *, fmi3EnterInitializationMode)
    LOAD(fmi3ExitInitializationModeTYPE *, fmi3ExitInitializationMode)
    LOAD(fmi3SetFloat64TYPE *, fmi3SetFloat64)
    LOAD(fmi3GetFloat64TYPE *, fmi3GetFloat64)
    LOAD(fmi3DoStepTYPE *, fmi3DoStep)
    LOAD(fmi3TerminateTYPE *, fmi3Terminate)
    LOAD(fmi3FreeInstanceTYPE *, fmi3FreeInstance)

    fmi3Instance instance = fmi3InstantiateCoSimulation(
        "c_host", token, resources, fmi3False, fmi3True, fmi3False, fmi3False, NULL, 0, NULL,
        log_message, NULL);
    if (!instance) { fprintf(stderr, "fmi3InstantiateCoSimulation failed\n"); return 3; }

    int i = 6;
    CHECK(fmi3EnterInitializationMode(instance, fmi3False, 0.0, 0.0, fmi3False, 0.0))
    for (; i < argc && strcmp(argv[i], "--") != 0; i++) {
        char *colon = strchr(argv[i], ':');
        char *equals = strchr(argv[i], '=');
        if (!colon || !equals) { fprintf(stderr, "bad value %s\n", argv[i]); return 1; }
        fmi3ValueReference vr = (fmi3ValueReference)atol(equals + 1);
        fmi3Float64 value = atof(colon + 1);
        CHECK(fmi3SetFloat64(instance, &vr, 1, &value, 1))
    }
    CHECK(fmi3ExitInitializationMode(instance))
    i++;  /* skip "--" */
    int n = argc - i;
    fmi3ValueReference *outputs = calloc((size_t)n, sizeof *outputs);
    fmi3Float64 *values = calloc((size_t)n, sizeof *values);
    for (int k = 0; k < n; k++) outputs[k] = (fmi3ValueReference)atol(argv[i + k]);

    for (int k = 0; k <= steps; k++) {
        fmi3Boolean event, terminate, early;
        fmi3Float64 last;
        if (k > 0)
            CHECK(fmi3DoStep(instance, (k - 1) * h, h, fmi3True, &event, &terminate, &early,
                             &last))
        CHECK(fmi3GetFloat64(instance, outputs, (size_t)n, values, (size_t)n))
        printf("%.17g", k * h);
        for (int j = 0; j < n; j++) printf(",%.17g", values[j]);
        printf("\n");
    }
    fmi3Terminate(instance);
    fmi3FreeInstance(instance);
    free(outputs);
    free(values);
    return 0;
}
