/* fmi3_glue.c: the FMI 3.0 co-simulation API of a C block, over the version-neutral core
 * fmu_instance.c and the block's model (fmu_model.h): the same model code as the FMI 2.0
 * build (fmi2_glue.c), so both builds compute the same numbers.
 *
 * Types: Real variables are fmi3Float64, Integer ones fmi3Int32, Boolean fmi3Boolean, String
 * fmi3String (orchestrator/builder/cbuild.py writes the FMI 3.0 modelDescription that way).
 * Co-simulation only, without event mode, intermediate updates or early return:
 * fmi3InstantiateCoSimulation refuses eventModeUsed and earlyReturnAllowed is ignored (no
 * step ever returns early). Memory comes from calloc/free (FMI 3.0 has no memory callbacks).
 * Not provided (fmi3Error): Model Exchange and Scheduled Execution, clocks, the other
 * numeric types and Binary, derivatives, dependencies, configuration mode, event mode.
 */
#include <stdlib.h>

#include "fmi3Functions.h"
#include "fmu_instance.h"

COMPILE_TIME_CHECK(status_numbers_agree_3, (int)fmi3OK == FMU_OK
                   && (int)fmi3Discard == FMU_DISCARD && (int)fmi3Error == FMU_ERROR);

/* The host's logger and environment (the FmuHost.host of an FMI 3.0 instance). */
typedef struct {
    fmi3LogMessageCallback log_message;
    fmi3InstanceEnvironment environment;
} Fmi3Host;

/* The core writes '%' as "%%" for FMI 2.0's format-string loggers; FMI 3.0's takes text. */
static void emit(void *host, const char *instance_name, int status, const char *category,
                 const char *message)
{
    const Fmi3Host *fmi3 = (const Fmi3Host *)host;
    char text[2048];
    size_t i, j = 0;
    (void)instance_name;  /* the FMI 3.0 logger knows its instance by the environment */
    if (!fmi3 || !fmi3->log_message)
        return;
    for (i = 0; message[i] != '\0' && j + 1 < sizeof text; ++i) {
        text[j++] = message[i];
        if (message[i] == '%' && message[i + 1] == '%')
            ++i;
    }
    text[j] = '\0';
    fmi3->log_message(fmi3->environment, (fmi3Status)status, category, text);
}

static void *allocate(void *host, size_t count, size_t size)
{
    (void)host;
    return calloc(count, size);
}

static void release(void *host, void *memory)
{
    (void)host;
    free(memory);
}

#define CHECKED(c) Instance *inst = fmu_instance_of(c); if (!inst) return fmi3Error

static double read_float64(const void *a, size_t i) { return ((const fmi3Float64 *)a)[i]; }
static double read_int32(const void *a, size_t i) { return ((const fmi3Int32 *)a)[i]; }
static double read_boolean(const void *a, size_t i) { return ((const fmi3Boolean *)a)[i] ? 1.0 : 0.0; }
static void write_float64(void *a, size_t i, double v) { ((fmi3Float64 *)a)[i] = v; }
static void write_int32(void *a, size_t i, double v) { ((fmi3Int32 *)a)[i] = (fmi3Int32)v; }
static void write_boolean(void *a, size_t i, double v) { ((fmi3Boolean *)a)[i] = v != 0.0; }

/* Scalar variables only: one value per value reference. */
static int scalar_counts(Instance *inst, size_t references, size_t values, const char *function)
{
    if (references == values)
        return 1;
    fmu_fail(inst, "%s: %s: %lu values for %lu value references (the variables are scalars)",
             inst->instance_name, function, (unsigned long)values, (unsigned long)references);
    return 0;
}

/* A type this FMU has no variable of: no value reference can be right. */
static fmi3Status no_such_type(fmi3Instance instance, const fmi3ValueReference vr[], size_t n,
                               const char *type, const char *function)
{
    CHECKED(instance);
    if (n == 0)
        return fmi3OK;
    return (fmi3Status)fmu_fail(inst, "%s: %s: no %s variable has the value reference %u",
                                inst->instance_name, function, type, vr ? vr[0] : 0u);
}

static fmi3Status refuse(fmi3Instance instance, const char *function, const char *why)
{
    return (fmi3Status)fmu_refuse_call(instance, function, why);
}

/* ---- life cycle */
const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    CHECKED(instance);
    return (fmi3Status)fmu_set_debug_logging(inst, loggingOn, nCategories, categories,
                                             "fmi3SetDebugLogging");
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName,
                                          fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible,
                                          fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   FMU_MODEL_IDENTIFIER " is a co-simulation FMU only");
    (void)instanceName;
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible,
                                         fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    FmuHost host;
    Fmi3Host *kept;
    Instance *inst;
    (void)resourcePath;        /* the models need no resource file */
    (void)visible;             /* nothing to show */
    (void)earlyReturnAllowed;  /* no step returns early */
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;  /* no intermediate updates (providesIntermediateUpdate false) */
    kept = (Fmi3Host *)calloc(1, sizeof *kept);
    if (!kept)
        return NULL;
    kept->log_message = logMessage;
    kept->environment = instanceEnvironment;
    host.emit = emit;
    host.allocate = allocate;
    host.release = release;
    host.host = kept;
    if (eventModeUsed) {
        emit(kept, instanceName, fmi3Error, "logStatusError",
             "fmi3InstantiateCoSimulation: event mode is not provided (hasEventMode=\"false\")");
        free(kept);
        return NULL;
    }
    inst = fmu_instantiate(instanceName, instantiationToken, &host, loggingOn,
                           "fmi3InstantiateCoSimulation");
    if (!inst)
        free(kept);
    return inst;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName,
                                               fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    return fmi3InstantiateModelExchange(instanceName, instantiationToken, resourcePath, visible,
                                        loggingOn, instanceEnvironment, logMessage);
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *inst = fmu_instance_of(instance);
    void *kept;
    if (!inst)
        return;
    kept = inst->host.host;
    fmu_free_instance(inst);
    free(kept);
}

/* FMI 3.0 gives the start time here (FMI 2.0 in fmi2SetupExperiment). */
fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined,
                                       fmi3Float64 tolerance, fmi3Float64 startTime,
                                       fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    CHECKED(instance);
    (void)toleranceDefined;  /* fixed-step integration: no error control to tune */
    (void)tolerance;
    (void)stopTimeDefined;   /* the models have no end of their own */
    (void)stopTime;
    if (fmu_setup(inst, startTime, "fmi3EnterInitializationMode") != FMU_OK)
        return fmi3Error;
    return (fmi3Status)fmu_enter_initialization(inst, "fmi3EnterInitializationMode");
}

/* Without event mode, a co-simulation FMU goes from here to step mode. */
fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    CHECKED(instance);
    return (fmi3Status)fmu_exit_initialization(inst, "fmi3ExitInitializationMode");
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    CHECKED(instance);
    return (fmi3Status)fmu_terminate(inst, "fmi3Terminate");
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    CHECKED(instance);
    return (fmi3Status)fmu_reset(inst);
}

/* ---- values of the four types the interface tables use */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Float64 values[], size_t nValues)
{
    CHECKED(instance);
    if (!scalar_counts(inst, nvr, nValues, "fmi3GetFloat64"))
        return fmi3Error;
    return (fmi3Status)fmu_get_numbers(inst, FMU_TYPE_REAL, vr, nvr, values, write_float64,
                                       "fmi3GetFloat64");
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Int32 values[], size_t nValues)
{
    CHECKED(instance);
    if (!scalar_counts(inst, nvr, nValues, "fmi3GetInt32"))
        return fmi3Error;
    return (fmi3Status)fmu_get_numbers(inst, FMU_TYPE_INTEGER, vr, nvr, values, write_int32,
                                       "fmi3GetInt32");
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          fmi3Boolean values[], size_t nValues)
{
    CHECKED(instance);
    if (!scalar_counts(inst, nvr, nValues, "fmi3GetBoolean"))
        return fmi3Error;
    return (fmi3Status)fmu_get_numbers(inst, FMU_TYPE_BOOLEAN, vr, nvr, values, write_boolean,
                                       "fmi3GetBoolean");
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         fmi3String values[], size_t nValues)
{
    CHECKED(instance);
    if (!scalar_counts(inst, nvr, nValues, "fmi3GetString"))
        return fmi3Error;
    return (fmi3Status)fmu_get_strings(inst, vr, nvr, values, "fmi3GetString");
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Float64 values[], size_t nValues)
{
    CHECKED(instance);
    if (!scalar_counts(inst, nvr, nValues, "fmi3SetFloat64"))
        return fmi3Error;
    return (fmi3Status)fmu_set_numbers(inst, FMU_TYPE_REAL, vr, nvr, values, read_float64,
                                       "fmi3SetFloat64");
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Int32 values[], size_t nValues)
{
    CHECKED(instance);
    if (!scalar_counts(inst, nvr, nValues, "fmi3SetInt32"))
        return fmi3Error;
    return (fmi3Status)fmu_set_numbers(inst, FMU_TYPE_INTEGER, vr, nvr, values, read_int32,
                                       "fmi3SetInt32");
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                          const fmi3Boolean values[], size_t nValues)
{
    CHECKED(instance);
    if (!scalar_counts(inst, nvr, nValues, "fmi3SetBoolean"))
        return fmi3Error;
    return (fmi3Status)fmu_set_numbers(inst, FMU_TYPE_BOOLEAN, vr, nvr, values, read_boolean,
                                       "fmi3SetBoolean");
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const fmi3String values[], size_t nValues)
{
    CHECKED(instance);
    if (!scalar_counts(inst, nvr, nValues, "fmi3SetString"))
        return fmi3Error;
    return (fmi3Status)fmu_set_strings(inst, vr, nvr, values, "fmi3SetString");
}

/* ---- the types no interface table uses */
#define NO_SUCH_TYPE(function, type, ctype, qualifier)                                          \
    fmi3Status function(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,      \
                        qualifier ctype values[], size_t nValues)                              \
    {                                                                                          \
        (void)values;                                                                          \
        (void)nValues;                                                                         \
        return no_such_type(instance, vr, nvr, type, #function);                               \
    }
NO_SUCH_TYPE(fmi3GetFloat32, "Float32", fmi3Float32, )
NO_SUCH_TYPE(fmi3GetInt8, "Int8", fmi3Int8, )
NO_SUCH_TYPE(fmi3GetUInt8, "UInt8", fmi3UInt8, )
NO_SUCH_TYPE(fmi3GetInt16, "Int16", fmi3Int16, )
NO_SUCH_TYPE(fmi3GetUInt16, "UInt16", fmi3UInt16, )
NO_SUCH_TYPE(fmi3GetUInt32, "UInt32", fmi3UInt32, )
NO_SUCH_TYPE(fmi3GetInt64, "Int64", fmi3Int64, )
NO_SUCH_TYPE(fmi3GetUInt64, "UInt64", fmi3UInt64, )
NO_SUCH_TYPE(fmi3SetFloat32, "Float32", fmi3Float32, const)
NO_SUCH_TYPE(fmi3SetInt8, "Int8", fmi3Int8, const)
NO_SUCH_TYPE(fmi3SetUInt8, "UInt8", fmi3UInt8, const)
NO_SUCH_TYPE(fmi3SetInt16, "Int16", fmi3Int16, const)
NO_SUCH_TYPE(fmi3SetUInt16, "UInt16", fmi3UInt16, const)
NO_SUCH_TYPE(fmi3SetUInt32, "UInt32", fmi3UInt32, const)
NO_SUCH_TYPE(fmi3SetInt64, "Int64", fmi3Int64, const)
NO_SUCH_TYPE(fmi3SetUInt64, "UInt64", fmi3UInt64, const)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return no_such_type(instance, vr, nvr, "Binary", "fmi3GetBinary");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return no_such_type(instance, vr, nvr, "Binary", "fmi3SetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        fmi3Clock values[])
{
    (void)values;
    return no_such_type(instance, vr, nvr, "Clock", "fmi3GetClock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                        const fmi3Clock values[])
{
    (void)values;
    return no_such_type(instance, vr, nvr, "Clock", "fmi3SetClock");
}

/* ---- FMU state */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    CHECKED(instance);
    return (fmi3Status)fmu_get_state(inst, FMUState, "fmi3GetFMUState");
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    CHECKED(instance);
    return (fmi3Status)fmu_set_state(inst, FMUState, "fmi3SetFMUState");
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    CHECKED(instance);
    return (fmi3Status)fmu_free_state(inst, FMUState, "fmi3FreeFMUState");
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState,
                                      size_t *size)
{
    CHECKED(instance);
    return (fmi3Status)fmu_serialized_state_size(inst, FMUState, size,
                                                 "fmi3SerializedFMUStateSize");
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState,
                                 fmi3Byte serializedState[], size_t size)
{
    CHECKED(instance);
    return (fmi3Status)fmu_serialize_state(inst, FMUState, serializedState, size,
                                           "fmi3SerializeFMUState");
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[],
                                   size_t size, fmi3FMUState *FMUState)
{
    CHECKED(instance);
    return (fmi3Status)fmu_deserialize_state(inst, serializedState, size, FMUState,
                                             "fmi3DeserializeFMUState");
}

/* ---- stepping */
fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation,
                      fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    int status;
    CHECKED(instance);
    (void)noSetFMUStatePriorToCurrentPoint;  /* the FMU keeps no history */
    status = fmu_do_step(inst, currentCommunicationPoint, communicationStepSize, "fmi3DoStep");
    if (eventHandlingNeeded)
        *eventHandlingNeeded = fmi3False;
    if (terminateSimulation)
        *terminateSimulation = inst->now.wants_to_terminate ? fmi3True : fmi3False;
    if (earlyReturn)
        *earlyReturn = fmi3False;
    if (lastSuccessfulTime)
        *lastSuccessfulTime = inst->now.time;
    return (fmi3Status)status;
}

/* ---- what is not provided */
fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return refuse(instance, "fmi3EnterEventMode", "no event mode (hasEventMode=\"false\")");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance,
                                               fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference;
    (void)nDependencies;
    return refuse(instance, "fmi3GetNumberOfVariableDependencies",
                  "not provided (providesPerElementDependencies=\"false\")");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return refuse(instance, "fmi3GetVariableDependencies",
                  "not provided (providesPerElementDependencies=\"false\")");
}

#define NO_DERIVATIVE(function)                                                                \
    fmi3Status function(fmi3Instance instance, const fmi3ValueReference unknowns[],            \
                        size_t nUnknowns, const fmi3ValueReference knowns[], size_t nKnowns,   \
                        const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[],     \
                        size_t nSensitivity)                                                   \
    {                                                                                          \
        (void)unknowns, (void)nUnknowns, (void)knowns, (void)nKnowns, (void)seed;              \
        (void)nSeed, (void)sensitivity, (void)nSensitivity;                                    \
        return refuse(instance, #function, "partial derivatives are not provided");            \
    }
NO_DERIVATIVE(fmi3GetDirectionalDerivative)
NO_DERIVATIVE(fmi3GetAdjointDerivative)

/* The calls of one argument that this FMU has no use for. */
#define NOT_PROVIDED(function, why)                                                            \
    fmi3Status function(fmi3Instance instance) { return refuse(instance, #function, why); }
NOT_PROVIDED(fmi3EnterConfigurationMode, "no structural parameters")
NOT_PROVIDED(fmi3ExitConfigurationMode, "no structural parameters")
NOT_PROVIDED(fmi3EvaluateDiscreteStates, "a co-simulation FMU without event mode")
NOT_PROVIDED(fmi3EnterContinuousTimeMode, "Model Exchange is not provided")
NOT_PROVIDED(fmi3EnterStepMode, "no event mode: initialization leads to step mode")

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, fmi3Float64 intervals[],
                                  fmi3IntervalQualifier qualifiers[])
{
    (void)intervals;
    (void)qualifiers;
    return no_such_type(instance, vr, nvr, "Clock", "fmi3GetIntervalDecimal");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    return no_such_type(instance, vr, nvr, "Clock", "fmi3GetIntervalFraction");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                               size_t nvr, fmi3Float64 shifts[])
{
    (void)shifts;
    return no_such_type(instance, vr, nvr, "Clock", "fmi3GetShiftDecimal");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)counters;
    (void)resolutions;
    return no_such_type(instance, vr, nvr, "Clock", "fmi3GetShiftFraction");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                                  size_t nvr, const fmi3Float64 intervals[])
{
    (void)intervals;
    return no_such_type(instance, vr, nvr, "Clock", "fmi3SetIntervalDecimal");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                   size_t nvr, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    (void)counters;
    (void)resolutions;
    return no_such_type(instance, vr, nvr, "Clock", "fmi3SetIntervalFraction");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference vr[],
                               size_t nvr, const fmi3Float64 shifts[])
{
    (void)shifts;
    return no_such_type(instance, vr, nvr, "Clock", "fmi3SetShiftDecimal");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference vr[],
                                size_t nvr, const fmi3UInt64 counters[],
                                const fmi3UInt64 resolutions[])
{
    (void)counters;
    (void)resolutions;
    return no_such_type(instance, vr, nvr, "Clock", "fmi3SetShiftFraction");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate;
    (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined;
    (void)nextEventTime;
    return refuse(instance, "fmi3UpdateDiscreteStates", "a co-simulation FMU without event mode");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance,
                                       fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode,
                                       fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    return refuse(instance, "fmi3CompletedIntegratorStep", "Model Exchange is not provided");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return refuse(instance, "fmi3SetTime", "Model Exchange is not provided");
}

/* The Model Exchange calls that take an array of continuous-state-sized values. */
#define NO_MODEL_EXCHANGE(function, qualifier)                                                 \
    fmi3Status function(fmi3Instance instance, qualifier fmi3Float64 values[], size_t n)       \
    {                                                                                          \
        (void)values;                                                                          \
        (void)n;                                                                               \
        return refuse(instance, #function, "Model Exchange is not provided");                  \
    }
NO_MODEL_EXCHANGE(fmi3SetContinuousStates, const)
NO_MODEL_EXCHANGE(fmi3GetContinuousStateDerivatives, )
NO_MODEL_EXCHANGE(fmi3GetEventIndicators, )
NO_MODEL_EXCHANGE(fmi3GetContinuousStates, )
NO_MODEL_EXCHANGE(fmi3GetNominalsOfContinuousStates, )

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    return refuse(instance, "fmi3GetNumberOfEventIndicators", "Model Exchange is not provided");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    return refuse(instance, "fmi3GetNumberOfContinuousStates", "Model Exchange is not provided");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[],
                                    size_t nvr, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    (void)vr;
    (void)nvr;
    (void)orders;
    (void)values;
    (void)nValues;
    return refuse(instance, "fmi3GetOutputDerivatives",
                  "not provided (maxOutputDerivativeOrder=\"0\")");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference;
    (void)activationTime;
    return refuse(instance, "fmi3ActivateModelPartition", "Scheduled Execution is not provided");
}
