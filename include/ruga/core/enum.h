// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// Enumerated string parameters (popup widgets). Each enum's options are passed in the order of its RUGA_*
// codes (code = index) and are the parameter's `options` metadata joined by "|"; unused slots are "". With
// uniform strings the runtime optimiser folds a parse to a constant (bakes are bit-identical to hand-written
// constants), so it costs nothing per shading point.

#ifndef RUGA_CORE_ENUM_H
#define RUGA_CORE_ENUM_H

// Index of value among the options o0..o4, or -1. (One return at the end: OSL's runtime optimiser folds the
// comparisons of uniform strings through straight-line assignments; an early return keeps the code.)
int ruga_enum_index(string value, string o0, string o1, string o2, string o3, string o4)
{
    int i = -1;
    if (o4 != "" && value == o4)
        i = 4;
    if (o3 != "" && value == o3)
        i = 3;
    if (o2 != "" && value == o2)
        i = 2;
    if (o1 != "" && value == o1)
        i = 1;
    if (value == o0)
        i = 0;
    return i;
}

// The index of a shader's enum parameter; an unknown value is an error naming the shader, the parameter and
// the options, and the first option is used.
int ruga_enum(string shader, string param, string value, string o0, string o1, string o2, string o3, string o4)
{
    int i = ruga_enum_index(value, o0, o1, o2, o3, o4);
    if (i < 0) {
        string list = format("\"%s\"", o0);
        if (o1 != "")
            list = concat(list, format(", \"%s\"", o1));
        if (o2 != "")
            list = concat(list, format(", \"%s\"", o2));
        if (o3 != "")
            list = concat(list, format(", \"%s\"", o3));
        if (o4 != "")
            list = concat(list, format(", \"%s\"", o4));
        error("%s: %s \"%s\" is not one of %s (using \"%s\")", shader, param, value, list, o0);
        i = 0;
    }
    return i;
}

#endif  // RUGA_CORE_ENUM_H
