#pragma once
// Paper 000's relative pose estimation (§III), one header for all of it: coarse orientation
// (eqs 7-8, then inv(J1)), fine orientation (eqs 9-12), A's invisible feature lines (eqs 13-14) and
// the position errors (eq 15). Each piece lives in its own file pair; they are pure functions of
// image lines, regions and the calibrated Jacobians. Pairing lines with model edges on a bench is
// a procedure (assembly/paper000_features.h).
#include "tracking/coarse_orientation.h"
#include "tracking/feature_lines_000.h"
#include "tracking/fine_orientation.h"
#include "tracking/position_error_000.h"
