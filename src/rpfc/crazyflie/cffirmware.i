// SWIG interface of rpfc (MIT): the Crazyflie firmware's controllers and power
// distribution as a Python extension, built by rpfc.crazyflie.firmware from a
// firmware checkout the user names. The firmware's own code is not in rpfc.
%module cffirmware
%include <stdint.i>

// GNU attributes (packed, aligned, ...) mean nothing to SWIG's parser.
#define __attribute__(x)

%{
#include "math3d.h"
#include "stabilizer_types.h"
#include "imu_types.h"
#include "controller_pid.h"
#include "position_controller.h"
#include "attitude_controller.h"
#include "pid.h"
#include "filter.h"
#include "num.h"
#include "controller_mellinger.h"
#include "controller_brescianini.h"
#include "controller_lee.h"
#include "power_distribution.h"
%}

%include "imu_types.h"
%include "stabilizer_types.h"
%include "controller_pid.h"
%include "controller_mellinger.h"
%include "controller_brescianini.h"
%include "controller_lee.h"
%include "power_distribution.h"
