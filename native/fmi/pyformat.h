/* Python's text for numbers, so that native messages read exactly like the Python FMUs' ones. */
#ifndef ARMCOSIM_PYFORMAT_H
#define ARMCOSIM_PYFORMAT_H

#include "armcosim_symbols.h"
/* Shared with the FMU's other C files: prefixed in a build with FMI2_ or FMI3_FUNCTION_PREFIX (armcosim_symbols.h). */
#define py_repr ARMCOSIM_SYMBOL(py_repr)
#define py_repr_sequence ARMCOSIM_SYMBOL(py_repr_sequence)
#define text_append ARMCOSIM_SYMBOL(text_append)

#include <stddef.h>

/* repr(x) of a Python float: the shortest text that reads back as x ("0.1", "1e-05", "inf", "-0.0"). */
void py_repr(double x, char *out, size_t size);
/* repr of a Python list or tuple of floats: "[a, b]" or "(a, b, c)". */
void py_repr_sequence(const double *values, size_t count, int tuple, char *out, size_t size);
/* Append formatted text to a buffer, never overflowing it. */
void text_append(char *out, size_t size, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

#endif
