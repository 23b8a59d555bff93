#include "dobibs/core/channels.hpp"

#include <algorithm>
#include <stdexcept>

namespace dobibs {

int ChannelLayout::add(std::string name, int size, std::string unit, std::string description) {
  if (name.empty()) throw std::invalid_argument("ChannelLayout: a channel needs a name");
  if (size < 1)
    throw std::invalid_argument("ChannelLayout: channel '" + name + "' declares " +
                                std::to_string(size) + " values (at least 1)");
  if (find(name))
    throw std::invalid_argument("ChannelLayout: channel '" + name + "' is declared twice");
  channels_.push_back({std::move(name), size, std::move(unit), std::move(description), size_});
  size_ += size;
  return static_cast<int>(channels_.size()) - 1;
}

const Channel* ChannelLayout::find(std::string_view name) const {
  for (const auto& c : channels_)
    if (c.name == name) return &c;
  return nullptr;
}

std::vector<std::string> ChannelLayout::columns() const { return channel_columns(channels_); }

std::vector<std::string> channel_columns(std::span<const Channel> channels) {
  std::vector<std::string> out;
  static const char* const kAxes[3] = {"x", "y", "z"};
  for (const auto& c : channels) {
    if (c.size == 1) {
      out.push_back(c.name);
      continue;
    }
    for (int k = 0; k < c.size; ++k)
      out.push_back(c.name + "_" + (c.size == 3 ? kAxes[k] : std::to_string(k)));
  }
  return out;
}

int channel_values(std::span<const Channel> channels) {
  int n = 0;
  for (const auto& c : channels) n += c.size;
  return n;
}

ChannelValues::ChannelValues(const ChannelLayout& layout)
    : layout_(&layout),
      values_(static_cast<std::size_t>(layout.size()), 0.0),
      marks_(static_cast<std::size_t>(layout.count()), 0) {}

void ChannelValues::begin() {
  written_ = 0;
  problem_index_ = -1;
  if (++stamp_ == 0) {  // after 2^32 evaluations: start the stamps again
    std::fill(marks_.begin(), marks_.end(), 0u);
    stamp_ = 1;
  }
}

bool ChannelValues::set(int index, std::span<const double> v) {
  if (index < 0 || index >= layout_->count() ||
      static_cast<int>(v.size()) != layout_->channels()[static_cast<std::size_t>(index)].size) {
    if (problem_index_ < 0) {
      problem_index_ = index < 0 || index >= layout_->count() ? layout_->count() : index;
      problem_size_ = static_cast<int>(v.size());
    }
    return false;
  }
  const Channel& c = layout_->channels()[static_cast<std::size_t>(index)];
  std::copy(v.begin(), v.end(), values_.begin() + c.offset);
  mark(index);
  return true;
}

void ChannelValues::set_all_zero() {
  std::fill(values_.begin(), values_.end(), 0.0);
  for (int i = 0; i < layout_->count(); ++i) mark(i);
}

std::string ChannelValues::problem() const {
  const auto& ch = layout_->channels();
  if (problem_index_ >= 0) {
    if (problem_index_ >= layout_->count())
      return "wrote channel index outside its " + std::to_string(layout_->count()) +
             " declared channels";
    const Channel& c = ch[static_cast<std::size_t>(problem_index_)];
    return "wrote " + std::to_string(problem_size_) + " values into channel '" + c.name +
           "', declared with " + std::to_string(c.size);
  }
  for (std::size_t i = 0; i < ch.size(); ++i)
    if (marks_[i] != stamp_)
      return "did not write channel '" + ch[i].name + "' (" + std::to_string(ch[i].size) +
             (ch[i].size == 1 ? " value" : " values") + " declared)";
  return "";
}

}  // namespace dobibs
