// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The 2x2 linear algebra under the include path that files outside include/ still use (tests/shaders/unit_sym2):
// the code is ruga/core/sym2.h. New code includes that.

#include "ruga/core/sym2.h"
