/* The example PD plug-in (examples/plugins/pd/pd.c) with one fault injected per build
 * (FAULT_<name>), for the tests of the host's checks at the plug-in boundary and of
 * check-controller. FAULT_NONE is the example itself under another file name. */
#include <math.h>
#include <string.h>

#define dobibs_plugin_entry pd_example_entry
#include "pd.c"
#undef dobibs_plugin_entry

static dobibs_plugin table;
static dobibs_channel logs[4];
static double shared_counter; /* FAULT_SHARED_STATE: state shared by every instance */

static int faulty_step(void* instance, const dobibs_input* in, dobibs_output* out, char* error,
                       size_t size) {
  int rc;
#if defined(FAULT_CRASH)
  if (in->t >= 1.0) {
    volatile int* volatile nowhere = 0;
    *nowhere = 1;
  }
#endif
  rc = pd_step(instance, in, out, error, size);
#if defined(FAULT_STEP_ERROR)
  if (in->t >= 1.0) return fail(error, size, "the law's integrator blew up");
#elif defined(FAULT_NAN)
  if (in->t >= 1.0) out->thrust = NAN;
#elif defined(FAULT_SHARED_STATE)
  shared_counter += 1e-3;
  out->thrust += shared_counter;
#elif defined(FAULT_HOVER_BIAS)
  out->thrust += 1.0;
#elif defined(FAULT_NAN_INPUT_OK)
  if (rc != DOBIBS_OK && strcmp(error, "non-finite input") == 0) {
    out->thrust = NAN;
    return DOBIBS_OK;
  }
#endif
  return rc;
}

DOBIBS_PLUGIN_EXPORT const dobibs_plugin* ENTRY_NAME(uint32_t host_abi_version) {
#if defined(FAULT_REFUSE_VERSION)
  (void)host_abi_version;
  return NULL;
#else
  table = *pd_example_entry(host_abi_version);
  memcpy(logs, kLogs, sizeof logs);
  table.logs = logs;
  table.step = faulty_step;
#if defined(FAULT_ABI)
  table.abi_version = 99;
#elif defined(FAULT_LOG_SHORT)
  logs[3].size = 4; /* declares 13 values, writes 12 */
#elif defined(FAULT_LOG_OVERFLOW)
  logs[3].size = 2; /* declares 11 values, writes 12 */
#elif defined(FAULT_BAD_TABLE)
  logs[2].size = 0;
#endif
  return &table;
#endif
}
