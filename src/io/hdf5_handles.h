#pragma once
// Move-only owners of HDF5 identifiers that close themselves, and the non-owning views the
// functions of the other hdf5_*.h headers take: a Location holds links (a file's root group or a
// group), a Node carries attributes (a file's root, a group or a dataset).
#include <hdf5.h>

#include <utility>

namespace shearcell::h5 {

namespace detail {

// Owns one HDF5 identifier and releases it with `Close`. Move-only: two owners would close twice.
template <herr_t (*Close)(hid_t)>
class UniqueId {
 public:
  UniqueId() = default;
  explicit UniqueId(hid_t id) : id_(id) {}
  UniqueId(UniqueId&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
  UniqueId& operator=(UniqueId&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  UniqueId(const UniqueId&) = delete;
  UniqueId& operator=(const UniqueId&) = delete;
  ~UniqueId() { reset(); }

  hid_t id() const { return id_; }
  bool valid() const { return id_ >= 0; }
  /// Gives up ownership without closing.
  hid_t release() noexcept { return std::exchange(id_, H5I_INVALID_HID); }
  // Destructors cannot report, so a failing close is ignored here; File::close() reports.
  void reset() noexcept {
    if (id_ >= 0) Close(id_);
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

}  // namespace detail

class File : public detail::UniqueId<H5Fclose> {
 public:
  using UniqueId::UniqueId;
  /// Closes now and reports failure (the last buffered writes happen here). Throws RunError.
  void close();
};
class Group : public detail::UniqueId<H5Gclose> {
 public:
  using UniqueId::UniqueId;
};
class Dataset : public detail::UniqueId<H5Dclose> {
 public:
  using UniqueId::UniqueId;
};
class Dataspace : public detail::UniqueId<H5Sclose> {
 public:
  using UniqueId::UniqueId;
};
class Datatype : public detail::UniqueId<H5Tclose> {
 public:
  using UniqueId::UniqueId;
};
class Attribute : public detail::UniqueId<H5Aclose> {
 public:
  using UniqueId::UniqueId;
};
class PropertyList : public detail::UniqueId<H5Pclose> {
 public:
  using UniqueId::UniqueId;
};
// Any object opened by H5Oopen (group, dataset or named datatype).
class Object : public detail::UniqueId<H5Oclose> {
 public:
  using UniqueId::UniqueId;
};

/// Non-owning view of a place that holds links: a file (its root group) or a group.
class Location {
 public:
  Location(const File& file) : id_(file.id()) {}     // NOLINT(google-explicit-constructor)
  Location(const Group& group) : id_(group.id()) {}  // NOLINT(google-explicit-constructor)
  hid_t id() const { return id_; }

 private:
  hid_t id_;
};

/// Non-owning view of anything attributes attach to: a file's root, a group or a dataset.
class Node {
 public:
  Node(const File& file) : id_(file.id()) {}           // NOLINT(google-explicit-constructor)
  Node(const Group& group) : id_(group.id()) {}        // NOLINT(google-explicit-constructor)
  Node(const Dataset& dataset) : id_(dataset.id()) {}  // NOLINT(google-explicit-constructor)
  Node(const Object& object) : id_(object.id()) {}     // NOLINT(google-explicit-constructor)
  hid_t id() const { return id_; }

 private:
  hid_t id_;
};

}  // namespace shearcell::h5
