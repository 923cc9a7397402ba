/* Benchmark stub of the Crazyflie firmware's param.h: the parameter table is not part of
 * the measured code, so every declaration macro expands to nothing. */
#ifndef __PARAM_H__
#define __PARAM_H__
#include <stdbool.h>
#include <stdint.h>
#define PARAM_UINT8 0
#define PARAM_UINT16 0
#define PARAM_UINT32 0
#define PARAM_INT8 0
#define PARAM_INT16 0
#define PARAM_INT32 0
#define PARAM_FLOAT 0
#define PARAM_RONLY 0
#define PARAM_PERSISTENT 0
#define PARAM_GROUP_START(NAME)
#define PARAM_GROUP_STOP(NAME)
#define PARAM_ADD(TYPE, NAME, ADDRESS)
#define PARAM_ADD_CORE(TYPE, NAME, ADDRESS)
#define PARAM_ADD_WITH_CALLBACK(TYPE, NAME, ADDRESS, CALLBACK)
#define PARAM_ADD_CORE_WITH_CALLBACK(TYPE, NAME, ADDRESS, CALLBACK)
#define PARAM_ADD_GROUP(TYPE, NAME, ADDRESS)
#endif
