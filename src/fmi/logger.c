/*
 * The FMI 2.0 logger callback is C-variadic (printf-style), which stable Rust cannot define.
 * This shim formats the message and hands the finished text to Rust
 * (vehsim_fmi2_log_message in src/fmi/logger.rs). Built into the static library
 * vehsim_fmi2_logger by the package's build script.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

/* The FMI 2.0 types used here (fmi2TypesPlatform.h, fmi2FunctionTypes.h). */
typedef void *fmi2ComponentEnvironment;
typedef const char *fmi2String;
typedef int fmi2Status;

/* Defined in Rust. */
extern void vehsim_fmi2_log_message(fmi2ComponentEnvironment environment,
                                    fmi2String instance_name, fmi2Status status,
                                    fmi2String category, fmi2String text);

void vehsim_fmi2_logger(fmi2ComponentEnvironment environment, fmi2String instance_name,
                        fmi2Status status, fmi2String category, fmi2String message, ...) {
    if (message == NULL) {
        vehsim_fmi2_log_message(environment, instance_name, status, category, "");
        return;
    }

    /* Most messages fit on the stack; a longer one is measured by the first attempt and
       formatted again into a buffer of the right size. */
    char stack_buffer[1024];
    va_list arguments;
    va_list arguments_again;
    va_start(arguments, message);
    va_copy(arguments_again, arguments);
    int length = vsnprintf(stack_buffer, sizeof stack_buffer, message, arguments);
    va_end(arguments);

    if (length < 0) {
        vehsim_fmi2_log_message(environment, instance_name, status, category,
                                "(the FMU logged a message that cannot be formatted)");
    } else if ((size_t)length < sizeof stack_buffer) {
        vehsim_fmi2_log_message(environment, instance_name, status, category, stack_buffer);
    } else {
        char *heap_buffer = malloc((size_t)length + 1);
        if (heap_buffer != NULL) {
            vsnprintf(heap_buffer, (size_t)length + 1, message, arguments_again);
            vehsim_fmi2_log_message(environment, instance_name, status, category, heap_buffer);
            free(heap_buffer);
        } else {
            /* Out of memory: the truncated text is better than nothing. */
            vehsim_fmi2_log_message(environment, instance_name, status, category, stack_buffer);
        }
    }
    va_end(arguments_again);
}
