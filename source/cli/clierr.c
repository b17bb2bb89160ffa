/*
 * clierr.c - cli_err (see clierr.h).
 */
#include "clierr.h"

#include <stdarg.h>
#include <stdio.h>

int cli_err(char *err, size_t errlen, const char *fmt, ...)
{
  if (err && errlen) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, errlen, fmt, ap);
    va_end(ap);
  }
  return -1;
}
