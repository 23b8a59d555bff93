#pragma once
namespace dobibs {
/// "major.minor.patch (git describe)" of the build.
const char* version_string();
}  // namespace dobibs
