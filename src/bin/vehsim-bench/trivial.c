/* A trivial FMI 2.0 co-simulation FMU for measuring the master's own cost per step: it accepts
 * every value reference below VALUE_COUNT, stores what is set, returns what was stored, and its
 * doStep does nothing. Compiled by vehsim-bench with the model description of a real FMU, so
 * the master exchanges exactly the same variables as with the real one. */
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#define EXPORT __attribute__((visibility("default")))
#define VALUE_COUNT 1024

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef const char *fmi2String;
typedef unsigned char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef struct {
    fmi2Real real[VALUE_COUNT];
    fmi2Integer integer[VALUE_COUNT];
    fmi2Boolean boolean[VALUE_COUNT];
} Trivial;

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String categories[]) {
    (void)c; (void)on; (void)n; (void)categories;
    return fmi2OK;
}
EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String location,
                                     const void *callbacks, fmi2Boolean visible, fmi2Boolean logging) {
    (void)name; (void)type; (void)guid; (void)location; (void)callbacks; (void)visible; (void)logging;
    return calloc(1, sizeof(Trivial));
}
EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }
EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined, fmi2Real tolerance,
                                      fmi2Real start, fmi2Boolean stop_defined, fmi2Real stop) {
    (void)c; (void)tolerance_defined; (void)tolerance; (void)start; (void)stop_defined; (void)stop;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c) { memset(c, 0, sizeof(Trivial)); return fmi2OK; }

#define ACCESSORS(Type, field)                                                                        \
    EXPORT fmi2Status fmi2Get##Type(fmi2Component c, const fmi2ValueReference vr[], size_t n,           \
                                    fmi2##Type value[]) {                                             \
        Trivial *t = c;                                                                               \
        for (size_t i = 0; i < n; i++) {                                                              \
            if (vr[i] >= VALUE_COUNT) return fmi2Error;                                               \
            value[i] = t->field[vr[i]];                                                               \
        }                                                                                             \
        return fmi2OK;                                                                                \
    }                                                                                                 \
    EXPORT fmi2Status fmi2Set##Type(fmi2Component c, const fmi2ValueReference vr[], size_t n,           \
                                    const fmi2##Type value[]) {                                       \
        Trivial *t = c;                                                                               \
        for (size_t i = 0; i < n; i++) {                                                              \
            if (vr[i] >= VALUE_COUNT) return fmi2Error;                                               \
            t->field[vr[i]] = value[i];                                                               \
        }                                                                                             \
        return fmi2OK;                                                                                \
    }
ACCESSORS(Real, real)
ACCESSORS(Integer, integer)
ACCESSORS(Boolean, boolean)

EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    (void)c; (void)vr;
    for (size_t i = 0; i < n; i++) value[i] = "";
    return fmi2OK;
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    (void)c; (void)vr; (void)n; (void)value;
    return fmi2OK;
}
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real time, fmi2Real step, fmi2Boolean no_set_prior) {
    (void)c; (void)time; (void)step; (void)no_set_prior;
    return fmi2OK;
}
