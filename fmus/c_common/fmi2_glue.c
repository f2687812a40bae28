/* fmi2_glue.c: the FMI 2.0 co-simulation API of a C block, over the version-neutral core
 * fmu_instance.c and the block's model (fmu_model.h). Nothing here knows the model.
 *
 * Behaviour (FMI 2.0.4): fmi2Instantiate checks the GUID and the type (co-simulation only)
 * and needs the host's allocateMemory and freeMemory (canNotUseMemoryManagementFunctions=
 * "false"): all memory comes from them. Not provided: directional derivatives, input and
 * output derivatives, asynchronous steps (fmi2Error); fmi2GetStatus and the status kinds
 * other than fmi2LastSuccessfulTime and fmi2Terminated answer fmi2Discard.
 */
#include "fmi2Functions.h"
#include "fmu_instance.h"

/* fmu_instance's Status numbers are FMI 2.0's. */
COMPILE_TIME_CHECK(status_numbers_agree, (int)fmi2OK == FMU_OK && (int)fmi2Discard == FMU_DISCARD
                                          && (int)fmi2Error == FMU_ERROR);

static void emit(void *host, const char *instance_name, int status, const char *category,
                 const char *message)
{
    const fmi2CallbackFunctions *callbacks = (const fmi2CallbackFunctions *)host;
    if (callbacks->logger)
        callbacks->logger(callbacks->componentEnvironment, instance_name, (fmi2Status)status,
                          category, message);
}

static void *allocate(void *host, size_t count, size_t size)
{
    return ((const fmi2CallbackFunctions *)host)->allocateMemory(count, size);
}

static void release(void *host, void *memory)
{
    if (memory)
        ((const fmi2CallbackFunctions *)host)->freeMemory(memory);
}

#define INSTANCE(c) fmu_instance_of(c)
#define CHECKED(c) Instance *inst = INSTANCE(c); if (!inst) return fmi2Error

static double read_real(const void *a, size_t i) { return ((const fmi2Real *)a)[i]; }
static double read_integer(const void *a, size_t i) { return ((const fmi2Integer *)a)[i]; }
static double read_boolean(const void *a, size_t i) { return ((const fmi2Boolean *)a)[i] ? 1.0 : 0.0; }
static void write_real(void *a, size_t i, double v) { ((fmi2Real *)a)[i] = v; }
static void write_integer(void *a, size_t i, double v) { ((fmi2Integer *)a)[i] = (fmi2Integer)v; }
static void write_boolean(void *a, size_t i, double v) { ((fmi2Boolean *)a)[i] = v != 0.0; }

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    CHECKED(c);
    return (fmi2Status)fmu_set_debug_logging(inst, loggingOn, nCategories, categories,
                                             "fmi2SetDebugLogging");
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{
    FmuHost host;
    Instance *inst;
    fmi2CallbackFunctions *kept;
    (void)fmuResourceLocation;  /* the models need no resource file */
    (void)visible;              /* nothing to show */
    if (!functions)
        return NULL;
    host.emit = emit;
    host.allocate = allocate;
    host.release = release;
    host.host = (void *)functions;
    if (!functions->allocateMemory || !functions->freeMemory) {
        emit(host.host, instanceName ? instanceName : "", fmi2Error, "logStatusError",
             "fmi2Instantiate: allocateMemory and freeMemory are needed "
             "(canNotUseMemoryManagementFunctions=\"false\")");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        emit(host.host, instanceName ? instanceName : "", fmi2Error, "logStatusError",
             "fmi2Instantiate: " FMU_MODEL_IDENTIFIER " is a co-simulation FMU only");
        return NULL;
    }
    /* a copy of the callbacks: the host's struct need not outlive the call (FMI 2.0, 2.1.5) */
    kept = (fmi2CallbackFunctions *)functions->allocateMemory(1, sizeof *kept);
    if (!kept)
        return NULL;
    *kept = *functions;
    host.host = kept;
    inst = fmu_instantiate(instanceName, fmuGUID, &host, loggingOn, "fmi2Instantiate");
    if (!inst)
        functions->freeMemory(kept);
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *inst = INSTANCE(c);
    fmi2CallbackFunctions *kept;
    fmi2CallbackFreeMemory free_memory;
    if (!inst)
        return;
    kept = (fmi2CallbackFunctions *)inst->host.host;
    free_memory = kept->freeMemory;
    fmu_free_instance(inst);
    free_memory(kept);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    CHECKED(c);
    (void)toleranceDefined;  /* fixed-step integration: no error control to tune */
    (void)tolerance;
    (void)stopTimeDefined;   /* the models have no end of their own */
    (void)stopTime;
    return (fmi2Status)fmu_setup(inst, startTime, "fmi2SetupExperiment");
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    CHECKED(c);
    return (fmi2Status)fmu_enter_initialization(inst, "fmi2EnterInitializationMode");
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    CHECKED(c);
    return (fmi2Status)fmu_exit_initialization(inst, "fmi2ExitInitializationMode");
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    CHECKED(c);
    return (fmi2Status)fmu_terminate(inst, "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component c)
{
    CHECKED(c);
    return (fmi2Status)fmu_reset(inst);
}

/* ---- values */
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{
    CHECKED(c);
    return (fmi2Status)fmu_get_numbers(inst, FMU_TYPE_REAL, vr, nvr, value, write_real,
                                       "fmi2GetReal");
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[])
{
    CHECKED(c);
    return (fmi2Status)fmu_get_numbers(inst, FMU_TYPE_INTEGER, vr, nvr, value, write_integer,
                                       "fmi2GetInteger");
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[])
{
    CHECKED(c);
    return (fmi2Status)fmu_get_numbers(inst, FMU_TYPE_BOOLEAN, vr, nvr, value, write_boolean,
                                       "fmi2GetBoolean");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[])
{
    CHECKED(c);
    return (fmi2Status)fmu_get_strings(inst, vr, nvr, value, "fmi2GetString");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{
    CHECKED(c);
    return (fmi2Status)fmu_set_numbers(inst, FMU_TYPE_REAL, vr, nvr, value, read_real,
                                       "fmi2SetReal");
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[])
{
    CHECKED(c);
    return (fmi2Status)fmu_set_numbers(inst, FMU_TYPE_INTEGER, vr, nvr, value, read_integer,
                                       "fmi2SetInteger");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[])
{
    CHECKED(c);
    return (fmi2Status)fmu_set_numbers(inst, FMU_TYPE_BOOLEAN, vr, nvr, value, read_boolean,
                                       "fmi2SetBoolean");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[])
{
    CHECKED(c);
    return (fmi2Status)fmu_set_strings(inst, vr, nvr, value, "fmi2SetString");
}

/* ---- FMU state */
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECKED(c);
    return (fmi2Status)fmu_get_state(inst, FMUstate, "fmi2GetFMUstate");
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    CHECKED(c);
    return (fmi2Status)fmu_set_state(inst, FMUstate, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    CHECKED(c);
    return (fmi2Status)fmu_free_state(inst, FMUstate, "fmi2FreeFMUstate");
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    CHECKED(c);
    return (fmi2Status)fmu_serialized_state_size(inst, FMUstate, size,
                                                 "fmi2SerializedFMUstateSize");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate,
                                 fmi2Byte serializedState[], size_t size)
{
    CHECKED(c);
    return (fmi2Status)fmu_serialize_state(inst, FMUstate, (unsigned char *)serializedState,
                                           size, "fmi2SerializeFMUstate");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[],
                                   size_t size, fmi2FMUstate *FMUstate)
{
    CHECKED(c);
    return (fmi2Status)fmu_deserialize_state(inst, (const unsigned char *)serializedState,
                                             size, FMUstate, "fmi2DeSerializeFMUstate");
}

/* ---- what is not provided */
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return (fmi2Status)fmu_refuse_call(c, "fmi2GetDirectionalDerivative",
                                       "not provided (providesDirectionalDerivative=\"false\")");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                       size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return (fmi2Status)fmu_refuse_call(
        c, "fmi2SetRealInputDerivatives",
        "the inputs are held over a step (canInterpolateInputs=\"false\")");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                        size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return (fmi2Status)fmu_refuse_call(c, "fmi2GetRealOutputDerivatives",
                                       "not provided (maxOutputDerivativeOrder=\"0\")");
}

/* ---- stepping */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    CHECKED(c);
    (void)noSetFMUStatePriorToCurrentPoint;  /* the FMU keeps no history */
    return (fmi2Status)fmu_do_step(inst, currentCommunicationPoint, communicationStepSize,
                                   "fmi2DoStep");
}

/* Steps are never asynchronous (fmi2DoStep never returns fmi2Pending): nothing to cancel. */
fmi2Status fmi2CancelStep(fmi2Component c)
{
    return (fmi2Status)fmu_refuse_call(c, "fmi2CancelStep", "no step is pending");
}

/* Status inquiries (FMI 2.0, 4.2.3): fmi2Discard where the information is not available. */
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s;
    (void)value;
    return INSTANCE(c) ? fmi2Discard : fmi2Error;  /* no step is ever pending */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    CHECKED(c);
    if (s != fmi2LastSuccessfulTime || !value)
        return fmi2Discard;
    *value = inst->now.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    return INSTANCE(c) ? fmi2Discard : fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    CHECKED(c);
    if (s != fmi2Terminated || !value)
        return fmi2Discard;
    *value = inst->now.wants_to_terminate ? fmi2True : fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    (void)value;
    return INSTANCE(c) ? fmi2Discard : fmi2Error;  /* fmi2PendingStatus: nothing pending */
}
