// Values checked against SLURM's syntax and quoted for the place they land in (slurm_script.hpp).
#include "slurm_script.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "dobibs/io/config.hpp"

namespace dobibs::slurm {

namespace {

bool is_control(unsigned char c) { return c < 0x20 || c == 0x7f; }

bool has_control(const std::string& s) {
  for (const char c : s)
    if (is_control(static_cast<unsigned char>(c))) return true;
  return false;
}

std::string escaped(const std::string& s) {
  std::string out;
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\n')
      out += "\\n";
    else if (c == '\t')
      out += "\\t";
    else if (c == '\r')
      out += "\\r";
    else if (is_control(c)) {
      char b[8];
      std::snprintf(b, sizeof b, "\\x%02x", c);
      out += b;
    } else
      out += ch;
  }
  return out;
}

[[noreturn]] void refuse(const std::string& what, const std::string& expected,
                         const std::string& value) {
  throw ConfigError(what + ": expected " + expected + ", got '" + shown(value) + "'");
}

bool all_digits(const std::string& s, size_t max_len) {
  if (s.empty() || s.size() > max_len) return false;
  for (const char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  return true;
}

bool name_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-' ||
         c == '+';
}

bool valid_name(const std::string& s) {
  if (s.empty() || s.size() > 128 || s[0] == '-' || s[0] == '.') return false;
  for (const char c : s)
    if (!name_char(c)) return false;
  return true;
}

const char* const kTimeForms =
    "a SLURM time limit: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS or INFINITE "
    "(e.g. 30 for 30 minutes, 02:00:00 for two hours, 1-12:00:00 for a day and a half)";

}  // namespace

std::string shown(const std::string& value) {
  std::string s = escaped(value.size() > 80 ? value.substr(0, 80) : value);
  if (value.size() > 80) s += "... (" + std::to_string(value.size()) + " bytes)";
  return s;
}

std::string shell_quote(const std::string& word) {
  std::string q = "'";
  for (const char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string sbatch_quote(const std::string& value) {
  bool plain = !value.empty();
  for (const char c : value)
    plain = plain && (std::isalnum(static_cast<unsigned char>(c)) ||
                      std::string_view("_.,:+=@/%-").find(c) != std::string_view::npos);
  if (plain) return value;
  std::string q = "\"";
  for (const char c : value) {
    if (c == '"' || c == '\\') q += '\\';
    q += c;
  }
  return q + "\"";
}

std::string pattern_path(const std::string& path, const std::string& what) {
  if (path.find('\\') != std::string::npos)
    throw ConfigError(what + ": '" + shown(path) +
                      "' holds a backslash, which SLURM drops from --output/--error file names "
                      "(the job logs would be written elsewhere); choose a path without one");
  std::string out;
  for (const char c : path) out += c == '%' ? std::string("%%") : std::string(1, c);
  return out;
}

std::string comment_text(const std::string& text) { return escaped(text); }

std::string job_name(const std::string& sweep_name) {
  std::string out;
  for (const char c : sweep_name) {
    if (out.size() >= 64) break;
    out +=
        (std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-') ? c : '_';
  }
  return out.empty() ? "dobibs-sweep" : out;
}

void check_partition(const std::string& value, const std::string& what) {
  const std::string expected =
      "a partition name or comma-separated names (letters, digits, '_', '.', '-', '+'; at most "
      "256 bytes), e.g. short or short,long";
  if (value.empty() || value.size() > 256) refuse(what, expected, value);
  size_t start = 0;
  while (true) {
    const size_t comma = value.find(',', start);
    if (!valid_name(value.substr(start, comma - start))) refuse(what, expected, value);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
}

void check_account(const std::string& value, const std::string& what) {
  if (!valid_name(value))
    refuse(what, "an account name (letters, digits, '_', '.', '-', '+'; at most 128 bytes)", value);
}

void check_mem(const std::string& value, const std::string& what) {
  size_t i = 0;
  while (i < value.size() && std::isdigit(static_cast<unsigned char>(value[i]))) ++i;
  bool ok = i > 0 && i <= 12;
  if (ok && i < value.size()) {
    const char u = static_cast<char>(std::toupper(static_cast<unsigned char>(value[i])));
    ok = u == 'K' || u == 'M' || u == 'G' || u == 'T';
    if (ok && i + 1 < value.size())
      ok = i + 2 == value.size() && (value[i + 1] == 'B' || value[i + 1] == 'b');
  }
  if (!ok)
    refuse(what,
           "a memory size as sbatch --mem takes it: a whole number of megabytes or one with the "
           "unit K, M, G or T (e.g. 4096, 500M, 2G; 0 asks for all of a node's memory)",
           value);
}

long parse_time(const std::string& value, const std::string& what) {
  std::string up;
  for (const char c : value) up += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (up == "INFINITE" || up == "UNLIMITED") return -1;
  long days = 0;
  std::string rest = value;
  const size_t dash = value.find('-');
  const bool has_days = dash != std::string::npos;
  if (has_days) {
    if (!all_digits(value.substr(0, dash), 4)) refuse(what, kTimeForms, value);
    days = std::stol(value.substr(0, dash));
    rest = value.substr(dash + 1);
  }
  std::vector<std::string> f;
  size_t start = 0;
  while (true) {
    const size_t colon = rest.find(':', start);
    f.push_back(rest.substr(start, colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  if (f.size() > 3) refuse(what, kTimeForms, value);
  // Every field: digits; the first without days up to 8 digits, every later one 0..59 (hours
  // after days 0..23).
  for (size_t k = 0; k < f.size(); ++k) {
    const bool first_free = k == 0 && !has_days;
    if (!all_digits(f[k], first_free ? 8 : 2)) refuse(what, kTimeForms, value);
    const long v = std::stol(f[k]);
    if (!first_free && v > (k == 0 ? 23 : 59)) refuse(what, kTimeForms, value);
  }
  long seconds = 0;
  const auto n = [&](size_t k) { return std::stol(f[k]); };
  if (has_days) {  // D-HH, D-HH:MM, D-HH:MM:SS
    seconds = days * 86400 + n(0) * 3600;
    if (f.size() > 1) seconds += n(1) * 60;
    if (f.size() > 2) seconds += n(2);
  } else if (f.size() == 1) {  // MM
    seconds = n(0) * 60;
  } else if (f.size() == 2) {  // MM:SS
    seconds = n(0) * 60 + n(1);
  } else {  // HH:MM:SS
    seconds = n(0) * 3600 + n(1) * 60 + n(2);
  }
  return seconds == 0 ? -1 : seconds;
}

std::string format_time(double seconds) {
  long minutes = static_cast<long>(std::ceil(std::max(seconds, 60.0) / 60.0 - 1e-9));
  const long d = minutes / 1440, h = minutes % 1440 / 60, m = minutes % 60;
  char b[48];
  if (d > 0)
    std::snprintf(b, sizeof b, "%ld-%02ld:%02ld:00", d, h, m);
  else
    std::snprintf(b, sizeof b, "%02ld:%02ld:00", h, m);
  return b;
}

std::string check_sbatch_option(const std::string& option, const std::string& what) {
  const std::string expected =
      "one sbatch option, --name or --name=value (or -X, -Xvalue), e.g. --qos=short or "
      "--constraint=intel";
  if (option.empty() || option.size() > 1024 || has_control(option)) refuse(what, expected, option);
  std::string name, value;
  bool has_value = false;
  if (option.rfind("--", 0) == 0) {
    const size_t eq = option.find('=');
    name = option.substr(2, eq == std::string::npos ? std::string::npos : eq - 2);
    has_value = eq != std::string::npos;
    if (has_value) value = option.substr(eq + 1);
    bool ok = !name.empty() && std::islower(static_cast<unsigned char>(name[0]));
    for (const char c : name)
      ok = ok && (std::islower(static_cast<unsigned char>(c)) ||
                  std::isdigit(static_cast<unsigned char>(c)) || c == '-');
    if (!ok) refuse(what, expected, option);
  } else if (option.size() >= 2 && option[0] == '-' &&
             std::isalpha(static_cast<unsigned char>(option[1]))) {
    static const std::map<char, std::string> kShort = {
        {'a', "array"},      {'o', "output"},    {'e', "error"},   {'c', "cpus-per-task"},
        {'t', "time"},       {'p', "partition"}, {'A', "account"}, {'d', "dependency"},
        {'J', "job-name"},   {'W', "wait"},      {'D', "chdir"},   {'q', "qos"},
        {'C', "constraint"}, {'N', "nodes"},     {'n', "ntasks"},  {'G', "gpus"}};
    const auto it = kShort.find(option[1]);
    if (it == kShort.end())
      refuse(what,
             expected +
                 " (write short options other than -A -C -D -G -N -c -n -q in their "
                 "long form)",
             option);
    name = it->second;
    has_value = option.size() > 2;
    value = option.substr(2);
  } else {
    refuse(what, expected, option);
  }
  static const std::map<std::string, std::string> kOwn = {
      {"array", "--max-array and --tasks (the plan writes each array)"},
      {"output", "nothing: the job logs go to DIR/slurm/, where the report points"},
      {"error", "nothing: the job logs go to DIR/slurm/, where the report points"},
      {"cpus-per-task", "-j N (the CPUs of each task)"},
      {"time", "--time"},
      {"partition", "--partition (or slurm.partition)"},
      {"account", "--account (or slurm.account)"},
      {"mem", "--mem (or slurm.mem)"},
      {"job-name", "the sweep's name (its `name:`)"},
      {"dependency", "nothing: submit.sh chains the arrays, the merge and the report job"},
      {"kill-on-invalid-dep", "nothing: submit.sh sets it on the merge job"},
      {"wrap", "nothing: the plan writes the batch script"},
      {"parsable", "nothing (submit.sh passes it)"},
      {"wait", "submit.sh --wait"},
      {"test-only", "sbatch --test-only DIR/sweep.sbatch"}};
  if (const auto it = kOwn.find(name); it != kOwn.end())
    throw ConfigError(what + ": '" + shown(option) + "' is an option the plan writes itself; use " +
                      it->second + " instead");
  if (name == "mem-per-cpu" || name == "mem-per-gpu") check_mem(value, what + " (--" + name + ")");
  if (name == "time-min") parse_time(value, what + " (--time-min)");
  std::string out = std::string("--").append(name);
  if (has_value) out.append("=").append(sbatch_quote(value));
  return out;
}

void check_path(const std::string& path, const std::string& what, bool bind) {
  if (has_control(path))
    throw ConfigError(what + ": '" + shown(path) +
                      "' holds a control character (a newline, tab, ...), which the generated "
                      "scripts do not carry; rename it");
  if (path.size() > 2048)
    throw ConfigError(what + ": '" + shown(path) + "' is longer than 2048 bytes");
  if (bind && path.find_first_of(":,") != std::string::npos)
    throw ConfigError(what + ": '" + shown(path) +
                      "' holds a ':' or ',', which an Apptainer --bind list cannot carry; "
                      "rename it or use a path without them");
}

void check_preamble(const std::string& text, const std::string& what) {
  if (text.find('\0') != std::string::npos)
    throw ConfigError(what + ": holds a NUL byte, which a shell script cannot carry");
  if (text.find('\r') != std::string::npos)
    throw ConfigError(what +
                      ": holds a carriage return (Windows CRLF line ends?); a shell reads it as "
                      "part of the command (convert the file with: sed -i 's/\\r$//' FILE)");
  // Syntax check by bash itself, where there is one (the login node has it as the nodes do).
  if (std::system("command -v bash >/dev/null 2>&1") != 0) return;
  char in[] = "/tmp/dobibs-preamble.XXXXXX";
  const int fd = ::mkstemp(in);
  if (fd < 0) return;
  const bool wrote = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
  ::close(fd);
  std::string err_path = std::string(in) + ".err";
  const std::string cmd = "bash -n " + shell_quote(in) + " 2>" + shell_quote(err_path);
  const int rc = wrote ? std::system(cmd.c_str()) : 0;
  std::string message;
  if (rc != 0) {
    if (FILE* f = std::fopen(err_path.c_str(), "r")) {
      char buf[512];
      while (std::fgets(buf, sizeof buf, f)) message += buf;
      std::fclose(f);
    }
    // bash names the temporary file; the user knows the text as `what`.
    for (size_t p = message.find(in); p != std::string::npos; p = message.find(in))
      message.replace(p, std::strlen(in), "preamble");
    while (!message.empty() && message.back() == '\n') message.pop_back();
  }
  ::unlink(in);
  ::unlink(err_path.c_str());
  if (rc != 0 && WIFEXITED(rc) && WEXITSTATUS(rc) != 127)
    throw ConfigError(what + ": not valid shell (bash -n): " + shown(message));
}

std::string heredoc_delimiter(const std::string& text) {
  for (int k = 0;; ++k) {
    std::string d = "DOBIBS_PREAMBLE_END";
    if (k > 0) d.append("_").append(std::to_string(k));
    if (("\n" + text + "\n").find("\n" + d + "\n") == std::string::npos) return d;
  }
}

std::string fill_template(const std::string& text,
                          const std::map<std::string, std::string>& values) {
  std::string out;
  size_t i = 0;
  while (i < text.size()) {
    const size_t at = text.find('@', i);
    if (at == std::string::npos) {
      out.append(text, i, std::string::npos);
      break;
    }
    out.append(text, i, at - i);
    size_t end = at + 1;
    while (end < text.size() &&
           (std::isupper(static_cast<unsigned char>(text[end])) ||
            std::isdigit(static_cast<unsigned char>(text[end])) || text[end] == '_'))
      ++end;
    if (end < text.size() && text[end] == '@' && end > at + 1) {
      const std::string name = text.substr(at + 1, end - at - 1);
      const auto it = values.find(name);
      if (it == values.end()) throw std::logic_error("template placeholder @" + name + "@ unset");
      out += it->second;
      i = end + 1;
    } else {
      out += '@';
      i = at + 1;
    }
  }
  return out;
}

}  // namespace dobibs::slurm
