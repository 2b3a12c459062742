/* ${name}.h: the force program of grasp "${spec_name}", exported by graspopt (docs/export.md).
 *
 * One call, no heap: ${name}_solve() maps the load (and the measured forces) to the program's data,
 * solves it with the generated QOCO solver in static memory, and reads the contact forces and the
 * joints' set-point changes out. Not re-entrant: one call at a time (the solver's workspace is static).
 *
 * Units and frames: SI, the frame of the spec's positions (the world / base frame).
 *   load[6]           the external wrench on the object: force [N], then moment [N·m] about the
 *                     spec's reference point.
 *   current_forces    NULL, or the measured t (${l} numbers, the order below) [N, N·m]: its preload is held
 *                     and dq moves from its state.
 *   t[${l}]            the contact forces on the object, world frame [N, N·m], contact by contact:
${contacts}
 *   dq[${q}]           the change of the joints' set-points [rad, or m for a prismatic joint]:
${joints}
 *   margin            the grasp's friction margin [N]: the smallest of the contacts' (NaN: none has one)
 */
#ifndef ${up}_H
#define ${up}_H

#define ${up}_L ${l}
#define ${up}_Q ${q}

enum ${name}_status {
  ${up}_OPTIMAL = 0,     /* solved: t, dq and margin are the answer */
  ${up}_INFEASIBLE = 1,  /* no solution found (the limits cannot hold, or the solver stopped): outputs zeroed */
  ${up}_INACCURATE = 2,  /* solved to the solver's reduced accuracy, the limits held to 1e-6 of the
                          data: outputs given, check them */
  ${up}_UNBALANCED = 3   /* the load has a part no contact force can resist: outputs zeroed */
};

typedef struct {
  double t[${up}_L > 0 ? ${up}_L : 1];
  double dq[${up}_Q > 0 ? ${up}_Q : 1];
  double margin;
  int holds;       /* 1: optimal and every margin >= -1e-7 N */
  int status;      /* enum ${name}_status */
  int iterations;  /* the solver's */
} ${name}_result;

#ifdef __cplusplus
extern "C" {
#endif
int ${name}_solve(const double load[6], const double *current_forces, ${name}_result *out);
unsigned long ${name}_static_bytes(void);  /* the solver's workspace and the baked data [bytes] */
#ifdef __cplusplus
}
#endif

#endif
