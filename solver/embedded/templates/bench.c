/* ${name}_bench.c: the median of 10,000 ${name}_solve() calls, timed in C (graspopt export). */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "${name}.h"

static const double LOADS[][6] = {
  ${rows}
};
#define N_LOADS ((int)(sizeof(LOADS) / sizeof(LOADS[0])))

static int by_value(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

int main(int argc, char **argv) {
  int runs = argc > 1 ? atoi(argv[1]) : 10000;
  if (runs < 1) runs = 1;
  double *times = malloc(sizeof(double) * (size_t)runs);
  if (!times) return 1;
  ${name}_result r;
  for (int k = 0; k < 100; ++k) ${name}_solve(LOADS[k % N_LOADS], NULL, &r);
  for (int k = 0; k < runs; ++k) {
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    ${name}_solve(LOADS[k % N_LOADS], NULL, &r);
    clock_gettime(CLOCK_MONOTONIC, &b);
    times[k] = (double)(b.tv_sec - a.tv_sec) + (double)(b.tv_nsec - a.tv_nsec) * 1e-9;
  }
  qsort(times, (size_t)runs, sizeof(double), by_value);
  printf("{\"median_s\": %.9g, \"best_s\": %.9g, \"runs\": %d, \"static_bytes\": %lu, \"status\": %d}\n",
         times[runs / 2], times[0], runs, ${name}_static_bytes(), r.status);
  free(times);
  return 0;
}
