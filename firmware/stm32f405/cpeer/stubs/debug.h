/* Benchmark stub of the Crazyflie firmware's debug.h: no console in the benchmark. */
#ifndef DEBUG_H_
#define DEBUG_H_
#define DEBUG_PRINT(fmt, ...)
#define DEBUG_PRINT_OS(fmt, ...)
#define DEBUG_PRINTI(fmt, ...)
#endif
