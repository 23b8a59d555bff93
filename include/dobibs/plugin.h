/* The controller plug-in ABI of dobibs-sim: a position/attitude law compiled outside this
 * repository, loaded from a shared library by `controller.type: plugin` (docs/plugins.md).
 *
 * Plain C (C99 and C++), no C++ types, no exceptions across the boundary. A plug-in exports one
 * function, dobibs_plugin_entry, that returns a table (dobibs_plugin) describing the law (its
 * name, its parameters, its state and log channels) and the functions that create, reset, step
 * and destroy one instance of it. The host checks the table's version before it calls anything
 * else, owns time, the law's state and the memory of every output, and checks every number it
 * receives: an error code, a non-finite output or a write beyond a declared size ends the run
 * with the recorded status controller_error, never the sweep.
 *
 * The law is a function of (parameters, time, measurement, reference, its own state) as the
 * built-in laws are (include/dobibs/core/controller.hpp): its state x lives in the host, which
 * integrates x' (continuous mode, or forward Euler / AB2 at the tick when sampled) or takes the
 * next state x(t + h) the law computes (DOBIBS_STATE_NEXT, sampled only). An instance may keep
 * private scratch memory, but two instances never share mutable data: a sweep flies one
 * instance per run, in several threads at once.
 *
 * Frames and units: N is the north-east-down world frame, B the front-right-down body frame;
 * SI units throughout (m, s, kg, N, N m, rad).
 *
 * Versioning: DOBIBS_PLUGIN_ABI_VERSION changes whenever a struct or a function of this header
 * changes in a way an existing plug-in would notice; the host refuses a table of another
 * version. Every struct the host passes starts with its struct_size, so that a later minor
 * revision may append fields. */
#ifndef DOBIBS_PLUGIN_H
#define DOBIBS_PLUGIN_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/** The version of this header's table and structs. */
#define DOBIBS_PLUGIN_ABI_VERSION 1u
/** The one symbol a plug-in exports. */
#define DOBIBS_PLUGIN_ENTRY_SYMBOL "dobibs_plugin_entry"

#if defined(_WIN32)
#define DOBIBS_PLUGIN_EXPORT __declspec(dllexport)
#else
#define DOBIBS_PLUGIN_EXPORT __attribute__((visibility("default")))
#endif

/** What every function returns. On DOBIBS_ERROR the function has written a message (a
 * NUL-terminated text of at most error_size bytes, e.g. "k_p must exceed k_d^2 / 4") into the
 * error buffer the host passed. */
enum dobibs_status { DOBIBS_OK = 0, DOBIBS_ERROR = 1 };

/** How the law's state advances (include/dobibs/core/controller.hpp, StateUpdate). */
enum dobibs_state_update {
  DOBIBS_STATE_DERIVATIVE = 0, /**< step writes x'; flies continuous or sampled */
  DOBIBS_STATE_NEXT = 1        /**< step writes x(t + h); flies sampled only */
};

/** The type of a parameter's value (all are passed as doubles). */
enum dobibs_param_kind {
  DOBIBS_PARAM_REAL = 0,    /**< any number in [min, max] */
  DOBIBS_PARAM_INTEGER = 1, /**< an integer in [min, max] */
  DOBIBS_PARAM_BOOLEAN = 2  /**< true (1) or false (0); min and max are ignored */
};

/** One named group of values of the law's state or log (core/channels.hpp, Channel). */
typedef struct dobibs_channel {
  const char* name;        /**< an identifier, unique within its list, e.g. "e_x" */
  int32_t size;            /**< number of values, 1..1024 */
  const char* unit;        /**< SI unit of every value, e.g. "m", "N m", "1" */
  const char* description; /**< what it is */
} dobibs_channel;

/** One parameter of the law: controller.plugin.params.<name> in a scenario. */
typedef struct dobibs_param {
  const char* name;        /**< an identifier, unique, e.g. "k_p" */
  int32_t kind;            /**< enum dobibs_param_kind */
  double default_value;    /**< used when the scenario does not set it; within [min, max] */
  double min, max;         /**< the admissible range (inclusive; may be +-infinity) */
  const char* unit;        /**< e.g. "1/s^2" */
  const char* description; /**< one line */
} dobibs_param;

/** The law's model of the vehicle (controller.model, defaulting to the plant's). */
typedef struct dobibs_model {
  double mass;       /**< m [kg] */
  double inertia[3]; /**< diag(J) [kg m^2] */
  double gravity;    /**< g [m/s^2], along +z of N */
} dobibs_model;

/** What create receives. */
typedef struct dobibs_setup {
  uint32_t struct_size; /**< sizeof(dobibs_setup) of the host */
  const double* params; /**< every parameter, in the table's order (defaults applied) */
  int32_t param_count;  /**< == the table's param_count */
  dobibs_model model;   /**< the law's model */
  double sample_period; /**< h = 1 / controller.rate [s] when sampled; 0 when continuous */
} dobibs_setup;

/** What the law sees at one evaluation. */
typedef struct dobibs_input {
  uint32_t struct_size; /**< sizeof(dobibs_input) of the host */
  double t;             /**< time [s] */
  double p[3];          /**< measured position in N [m] */
  double v[3];          /**< measured velocity in N [m/s] */
  double R[9];          /**< measured attitude R_NB, row-major (R[3 i + j] = R_ij) */
  double omega[3];      /**< measured body rate in B [rad/s] */
  double ref[5][3];     /**< ref[k] = d^k p_d / dt^k in N [m/s^k], k = 0..4 */
  const double* x;      /**< the law's state (state_size values, declaration order) */
  int32_t x_size;       /**< == the sum of the state channels' sizes */
  double h;             /**< sample period [s] (0 when continuous) */
} dobibs_input;

/** What the law writes at one evaluation (the host owns every buffer). */
typedef struct dobibs_output {
  uint32_t struct_size;             /**< sizeof(dobibs_output) of the host */
  double thrust;                    /**< collective u [N] along -b3 */
  double torque[3];                 /**< tau [N m] in B */
  int32_t has_angular_acceleration; /**< set to 1 to pass angular_acceleration */
  double angular_acceleration[3];   /**< omega_dot [rad/s^2] in B the law assigns (optional) */
  double* x_update;                 /**< x' or x(t + h) (per state_update): x_size values */
  int32_t x_size;
  double* log;      /**< NULL when no log is wanted; else every log value, declaration order */
  int32_t log_size; /**< == the sum of the log channels' sizes (0 when log is NULL) */
} dobibs_output;

/** The table a plug-in returns. Every pointer stays valid until the library is unloaded. */
typedef struct dobibs_plugin {
  uint32_t abi_version;    /**< DOBIBS_PLUGIN_ABI_VERSION the plug-in was compiled with */
  uint32_t struct_size;    /**< sizeof(dobibs_plugin) */
  const char* name;        /**< the law's name in outputs, e.g. "PD" */
  const char* description; /**< one line */
  int32_t state_update;    /**< enum dobibs_state_update */
  const dobibs_param* params;
  int32_t param_count;
  const dobibs_channel* states; /**< the law's own state (integrators, filters) */
  int32_t state_count;
  const dobibs_channel* logs; /**< the intermediates it logs (/controller/<name> in traces) */
  int32_t log_count;

  /** A new instance from its parameters and model; *instance is passed to every other call.
   * Rejecting parameters (a combination the schema's ranges cannot express) is an error. */
  int (*create)(const dobibs_setup* setup, void** instance, char* error, size_t error_size);
  /** The state at switch-on, given the first measurement (in->x is NULL): writes x0. */
  int (*reset)(void* instance, const dobibs_input* in, double* x0, int32_t x_size, char* error,
               size_t error_size);
  /** One evaluation: the command, the state update and (when out->log is not NULL) the log. */
  int (*step)(void* instance, const dobibs_input* in, dobibs_output* out, char* error,
              size_t error_size);
  /** Frees the instance (never fails). */
  void (*destroy)(void* instance);
} dobibs_plugin;

/** The entry point's type. host_abi_version is the host's DOBIBS_PLUGIN_ABI_VERSION; a plug-in
 * may return NULL when it cannot serve that version. */
typedef const dobibs_plugin* (*dobibs_plugin_entry_fn)(uint32_t host_abi_version);

#ifdef __cplusplus
}
#endif

#endif /* DOBIBS_PLUGIN_H */
