// SPDX-License-Identifier: BSD-3-Clause
// Copyright Contributors to the Ruga Project.
//
// ruga_wrinkles' body under the installed path that tests/tools/test_integration_usd.py checks for: the code is
// ruga/body/wrinkles.h. New code includes that.

#include "ruga/body/wrinkles.h"
