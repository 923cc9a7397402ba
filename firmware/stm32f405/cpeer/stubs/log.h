/* Benchmark stub of the Crazyflie firmware's log.h: the log table is not part of the
 * measured code, so every declaration macro expands to nothing. */
#ifndef __LOG_H__
#define __LOG_H__
#include <stdbool.h>
#include <stdint.h>
#define LOG_UINT8 1
#define LOG_UINT16 2
#define LOG_UINT32 3
#define LOG_INT8 4
#define LOG_INT16 5
#define LOG_INT32 6
#define LOG_FLOAT 7
#define LOG_FP16 8
#define LOG_GROUP_START(NAME)
#define LOG_GROUP_STOP(NAME)
#define LOG_ADD(TYPE, NAME, ADDRESS)
#define LOG_ADD_CORE(TYPE, NAME, ADDRESS)
#define LOG_ADD_BY_FUNCTION(TYPE, NAME, ADDRESS)
#define LOG_ADD_GROUP(TYPE, NAME, ADDRESS)
#define STATS_CNT_RATE_INIT(s, i)
#define STATS_CNT_RATE_EVENT(s)
#define STATS_CNT_RATE_LOG_ADD(NAME, s)
#endif
