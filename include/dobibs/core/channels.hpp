// Declared channels: one declaration of a packed vector of named values (a controller's state,
// or the intermediates it logs) that gives their names, sizes, units, offsets and column names,
// and typed handles through which the values are read and written. A law declares its channels
// once, when it is built; the host checks what the law writes against the declaration.
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dobibs/core/math.hpp"

namespace dobibs {

/// One named group of values in a packed vector.
struct Channel {
  std::string name;         ///< e.g. "d_hat", "delta1", "u"
  int size = 1;             ///< number of values (>= 1)
  std::string unit;         ///< SI unit of every value, e.g. "N", "m s", "1"
  std::string description;  ///< what it is, with the equation it comes from
  int offset = 0;           ///< index of its first value in the packed vector
};

/// A handle to a declared channel of N values: its index in the declaration and its offset.
template <int N>
struct ChannelId {
  int index = -1;
  int offset = -1;
};

/// The declaration of a packed vector: channels in order, each at the next free offset.
class ChannelLayout {
 public:
  /// Declares the next channel of N values; std::invalid_argument for an empty or repeated name.
  template <int N>
  ChannelId<N> add(std::string name, std::string unit, std::string description) {
    static_assert(N >= 1, "a channel holds at least one value");
    const int i = add(std::move(name), N, std::move(unit), std::move(description));
    return {i, channels_[static_cast<std::size_t>(i)].offset};
  }
  /// Declares the next channel of `size` values (size known only at run time); its index.
  int add(std::string name, int size, std::string unit, std::string description);

  const std::vector<Channel>& channels() const { return channels_; }
  /// Number of channels.
  int count() const { return static_cast<int>(channels_.size()); }
  /// Number of values of the packed vector.
  int size() const { return size_; }
  /// The channel called `name`, or nullptr.
  const Channel* find(std::string_view name) const;
  /// Column names of the values: <name> for one value, <name>_x/_y/_z for three, else
  /// <name>_0, <name>_1, ... (state names, eval-controller's header).
  std::vector<std::string> columns() const;

 private:
  std::vector<Channel> channels_;
  int size_ = 0;
};

/// Column names of a channel list (ChannelLayout::columns for a list that is not a layout).
std::vector<std::string> channel_columns(std::span<const Channel> channels);
/// Number of values of a channel list.
int channel_values(std::span<const Channel> channels);

/// Reading and writing a declared channel of a packed vector.
inline double get(std::span<const double> x, ChannelId<1> c) {
  return x[static_cast<std::size_t>(c.offset)];
}
inline Vec3 get(std::span<const double> x, ChannelId<3> c) {
  const auto o = static_cast<std::size_t>(c.offset);
  return {x[o], x[o + 1], x[o + 2]};
}
inline void put(std::span<double> x, ChannelId<1> c, double v) {
  x[static_cast<std::size_t>(c.offset)] = v;
}
inline void put(std::span<double> x, ChannelId<3> c, const Vec3& v) {
  const auto o = static_cast<std::size_t>(c.offset);
  x[o] = v.x();
  x[o + 1] = v.y();
  x[o + 2] = v.z();
}

/// The values of a layout at one evaluation, written by the law channel by channel. The host
/// owns it (its storage is allocated once) and checks, after each evaluation, that the law
/// wrote every declared channel with its declared number of values (complete()).
class ChannelValues {
 public:
  explicit ChannelValues(const ChannelLayout& layout);

  /// Forgets which channels were written (the values stay until overwritten).
  void begin();
  void set(ChannelId<1> c, double v) {
    values_[static_cast<std::size_t>(c.offset)] = v;
    mark(c.index);
  }
  void set(ChannelId<3> c, const Vec3& v) {
    const auto o = static_cast<std::size_t>(c.offset);
    values_[o] = v.x();
    values_[o + 1] = v.y();
    values_[o + 2] = v.z();
    mark(c.index);
  }
  void set(ChannelId<4> c, const Vec4& v) {
    const auto o = static_cast<std::size_t>(c.offset);
    for (int k = 0; k < 4; ++k) values_[o + static_cast<std::size_t>(k)] = v[k];
    mark(c.index);
  }
  /// Writes channel `index` from `v`; a size that differs from the declaration (or an index
  /// outside it) is recorded as the first problem and returns false, writing nothing.
  bool set(int index, std::span<const double> v);
  /// Writes 0 into every channel (a law's log when it returns before computing it).
  void set_all_zero();

  /// True when every declared channel was written, each with its declared size, since begin().
  bool complete() const { return written_ == layout_->count() && problem_index_ < 0; }
  /// What complete() found wrong, for an error message naming the channel ("" when complete).
  std::string problem() const;
  std::span<const double> values() const { return values_; }
  const ChannelLayout& layout() const { return *layout_; }

 private:
  void mark(int index) {
    auto& m = marks_[static_cast<std::size_t>(index)];
    if (m != stamp_) {
      m = stamp_;
      ++written_;
    }
  }

  const ChannelLayout* layout_;
  std::vector<double> values_;
  std::vector<unsigned> marks_;  ///< stamp_ when written since the last begin()
  unsigned stamp_ = 1;
  int written_ = 0;
  int problem_index_ = -1;
  int problem_size_ = 0;
};

}  // namespace dobibs
