// Text that goes into the SLURM scripts `sweep --plan` writes: every value is either checked
// against SLURM's own syntax or quoted for the place it lands in (a shell word, an #SBATCH
// value, a filename pattern, a comment), so that no value can become a command or a directive.
// Private to src/cli (sweep_slurm.cpp).
#pragma once

#include <map>
#include <string>

namespace dobibs::slurm {

/// A value as shown in an error message: control characters as \n, \t, \xNN; at most 80 bytes.
std::string shown(const std::string& value);
/// One word for a POSIX shell: single-quoted, each ' written as '\''.
std::string shell_quote(const std::string& word);
/// A value on an #SBATCH line. sbatch splits those lines like a shell (whitespace separates,
/// an unquoted # starts a comment, double quotes group): as it is when it holds only letters,
/// digits and _ . , : + = @ / % -, else double-quoted with " and \ escaped.
std::string sbatch_quote(const std::string& value);
/// A path inside an #SBATCH --output/--error filename pattern, before the pattern's own part:
/// % doubled (SLURM would expand %A, %j, ... in it), then sbatch_quote'd by the caller.
/// ConfigError for a backslash (slurmd drops it: the logs would go elsewhere).
std::string pattern_path(const std::string& path, const std::string& what);
/// Text for a # comment line: control characters escaped as in shown(), so a newline in a path
/// cannot end the comment and start a command.
std::string comment_text(const std::string& text);
/// The job name from the sweep's name: letters, digits and _ . - kept, anything else as _,
/// at most 64 characters.
std::string job_name(const std::string& sweep_name);

/// ConfigError unless `value` is a SLURM partition list: names of letters, digits, _ . - +
/// (not starting with - or .), separated by commas, at most 256 bytes.
void check_partition(const std::string& value, const std::string& what);
/// ConfigError unless `value` is one account (or QOS-like) name as in check_partition.
void check_account(const std::string& value, const std::string& what);
/// ConfigError unless `value` is a memory size as sbatch --mem takes it: an integer (MB) with an
/// optional unit K, M, G or T (any case, optionally followed by B), e.g. 2G, 500M, 4096.
void check_mem(const std::string& value, const std::string& what);
/// A time limit in SLURM's syntax (MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS, INFINITE or
/// UNLIMITED) in seconds; -1 for no limit (INFINITE, UNLIMITED or 0). ConfigError naming `what`
/// and the accepted forms otherwise (e.g. for "2h").
long parse_time(const std::string& value, const std::string& what);
/// Seconds as a SLURM time limit, rounded up to whole minutes: HH:MM:00 or D-HH:MM:00.
std::string format_time(double seconds);
/// ConfigError unless `option` is one sbatch option the plan can pass on (--name, --name=value,
/// -X or -Xvalue, no control characters) and not one the plan writes itself (--array, --output,
/// --error, --cpus-per-task, --time, --partition, --account, --mem, --job-name, --dependency,
/// --wrap, ...: `instead` names the flag to use). Returns the #SBATCH text with its value
/// quoted (sbatch_quote).
std::string check_sbatch_option(const std::string& option, const std::string& what);
/// ConfigError when a path cannot be written into the scripts: control characters, or (when
/// `bind`) a ':' or ',' that an Apptainer --bind list cannot carry.
void check_path(const std::string& path, const std::string& what, bool bind = false);
/// ConfigError when the preamble cannot be embedded or run as shell: a NUL byte, a carriage
/// return (CRLF line ends), or a syntax error found by `bash -n` (when bash is available).
void check_preamble(const std::string& text, const std::string& what);
/// A here-document delimiter that no line of `text` equals.
std::string heredoc_delimiter(const std::string& text);

/// The template text with each @NAME@ replaced from `values` in one pass (a value is never
/// scanned again, so a value holding "@X@" stays as it is). Throws std::logic_error on a
/// @NAME@ missing from `values`.
std::string fill_template(const std::string& text,
                          const std::map<std::string, std::string>& values);

}  // namespace dobibs::slurm
