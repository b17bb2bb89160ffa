/*
 * clierr.h - the CLI's error reporting into a caller-owned buffer.
 */
#ifndef ELASTICA_CLI_CLIERR_H
#define ELASTICA_CLI_CLIERR_H

#include <stddef.h>

/* Formats the message into err (errlen bytes, may be NULL / 0) and returns -1, so a caller
 * can write `return cli_err(err, errlen, "...", ...);`. */
int cli_err(char *err, size_t errlen, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

#endif /* ELASTICA_CLI_CLIERR_H */
