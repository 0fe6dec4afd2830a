// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// The integer hash under the include path that files outside include/ still use (tests/shaders/unit_hash): the
// code is ruga/core/hash.h. New code includes that.

#include "ruga/core/hash.h"
