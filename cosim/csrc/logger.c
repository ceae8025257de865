/* The FMI 2.0 logger callback is variadic, which stable Rust cannot define.
 * This shim formats the message with vsnprintf and hands the finished text to
 * the importer's Rust side together with the component environment. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

extern void cosim_fmi2_log_message(void *environment, const char *instance_name,
                                     int status, const char *category,
                                     const char *message);

void cosim_fmi2_logger(void *environment, const char *instance_name, int status,
                         const char *category, const char *message, ...) {
    char local[512];
    va_list args;
    int needed;

    if (message == NULL) {
        cosim_fmi2_log_message(environment, instance_name, status, category, "");
        return;
    }
    va_start(args, message);
    needed = vsnprintf(local, sizeof local, message, args);
    va_end(args);
    if (needed < 0) {
        /* Not a valid format: report the raw text rather than nothing. */
        cosim_fmi2_log_message(environment, instance_name, status, category, message);
        return;
    }
    if ((size_t)needed < sizeof local) {
        cosim_fmi2_log_message(environment, instance_name, status, category, local);
        return;
    }
    {
        char *heap = malloc((size_t)needed + 1);
        if (heap == NULL) {
            cosim_fmi2_log_message(environment, instance_name, status, category, local);
            return;
        }
        va_start(args, message);
        vsnprintf(heap, (size_t)needed + 1, message, args);
        va_end(args);
        cosim_fmi2_log_message(environment, instance_name, status, category, heap);
        free(heap);
    }
}
