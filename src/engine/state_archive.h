#pragma once
// One list of the state's fields serves both directions of a checkpoint: a `visit(archive)` names
// every field once, and the saving archive writes what the loading archive reads, so the two can
// never drift apart. The analysis accumulators (src/analysis/) take either archive as a template
// parameter, so they name their fields the same way without depending on the engine.
#include <cstdint>
#include <string>
#include <type_traits>
#include <vector>

#include "src/core/aligned_vector.h"
#include "src/core/errors.h"
#include "src/io/checkpoint_file.h"

namespace shearcell {

class SavingArchive {
 public:
  explicit SavingArchive(io::CheckpointData& data) : data_(data) {}
  static constexpr bool kLoading = false;
  void real(const std::string& name, double& v) { data_.reals[name] = {v}; }
  template <class Integer>
  void integer(const std::string& name, Integer& v) {
    data_.integers[name] = {static_cast<std::int64_t>(v)};
  }
  template <class Vector>
  void reals(const std::string& name, Vector& v) {
    data_.reals[name].assign(v.begin(), v.end());
  }
  template <class Vector>
  void integers(const std::string& name, Vector& v) {
    data_.integers[name].assign(v.begin(), v.end());
  }
  void text(const std::string& name, std::string& v) { data_.texts[name] = v; }

 private:
  io::CheckpointData& data_;
};

class LoadingArchive {
 public:
  LoadingArchive(const io::CheckpointData& data, std::string file)
      : data_(data), file_(std::move(file)) {}
  static constexpr bool kLoading = true;
  void real(const std::string& name, double& v) { v = one(data_.reals, name); }
  template <class Integer>
  void integer(const std::string& name, Integer& v) {
    v = static_cast<Integer>(one(data_.integers, name));
  }
  template <class Vector>
  void reals(const std::string& name, Vector& v) {
    const auto& stored = find(data_.reals, name);
    v.assign(stored.begin(), stored.end());
  }
  template <class Vector>
  void integers(const std::string& name, Vector& v) {
    const auto& stored = find(data_.integers, name);
    v.resize(stored.size());
    for (std::size_t k = 0; k < stored.size(); ++k)
      v[k] = static_cast<typename Vector::value_type>(stored[k]);
  }
  void text(const std::string& name, std::string& v) { v = find(data_.texts, name); }
  /// Whether a real field is stored (for fields written only in some states).
  bool has_real(const std::string& name) const { return data_.reals.contains(name); }
  /// The names of the stored integer fields that start with `prefix`, for fields whose names the
  /// loading side cannot list itself (ascending).
  std::vector<std::string> integer_names(const std::string& prefix) const {
    std::vector<std::string> names;
    for (auto it = data_.integers.lower_bound(prefix);
         it != data_.integers.end() && it->first.starts_with(prefix); ++it)
      names.push_back(it->first);
    return names;
  }

 private:
  template <class Map>
  const typename Map::mapped_type& find(const Map& map, const std::string& name) const {
    const auto it = map.find(name);
    if (it == map.end())
      throw InputError(file_ + ": not a checkpoint of this shearcell version (it lacks '" + name +
                       "')");
    return it->second;
  }
  template <class Map>
  typename Map::mapped_type::value_type one(const Map& map, const std::string& name) const {
    const auto& v = find(map, name);
    if (v.size() != 1)
      throw InputError(file_ + ": corrupted checkpoint ('" + name + "' is not a scalar)");
    return v[0];
  }
  const io::CheckpointData& data_;
  std::string file_;
};

}  // namespace shearcell
