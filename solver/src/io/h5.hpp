// A thin RAII layer over the HDF5 C API: files, groups, datasets (chunked and compressed), attributes.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include "io/output.hpp"

namespace silo::h5 {

class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept;
  ~Handle();
  hid_t id() const { return id_; }
  operator hid_t() const { return id_; }
  // Gives up ownership (the caller closes it and checks the status).
  hid_t release() {
    hid_t id = id_;
    id_ = -1;
    return id;
  }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// Throws silo::RunError / InputError with the file name on failure.
Handle open_file(const std::string& path);  // read-only; InputError if missing, truncated or not HDF5
Handle group(hid_t parent, const std::string& path);       // create (with parents)
Handle open_group(hid_t parent, const std::string& path);  // open existing
bool exists(hid_t parent, const std::string& path);
// The names of a group's members, in HDF5's name order.
std::vector<std::string> member_names(hid_t parent, const std::string& group);

// Datasets: dims as given; chunked + deflate when larger than a few KiB.
void write(hid_t parent, const std::string& name, const std::vector<double>& v, const std::vector<hsize_t>& dims);
void write(hid_t parent, const std::string& name, const std::vector<int64_t>& v, const std::vector<hsize_t>& dims);
void write(hid_t parent, const std::string& name, const std::vector<uint64_t>& v, const std::vector<hsize_t>& dims);
// The same with an HDF5 fill value set on the dataset (H5Pset_fill_value): H5MD's marker of absent slots.
void write_filled(hid_t parent, const std::string& name, const std::vector<int64_t>& v, const std::vector<hsize_t>& dims,
                  int64_t fill);
// A hard link `link` to the existing object `target`, both paths relative to `loc` (H5MD shares step/time so).
void hard_link(hid_t loc, const std::string& target, const std::string& link);
void write_string(hid_t parent, const std::string& name, const std::string& s);

std::vector<double> read_doubles(hid_t parent, const std::string& name, std::vector<hsize_t>* dims = nullptr);
std::vector<int64_t> read_ints(hid_t parent, const std::string& name, std::vector<hsize_t>* dims = nullptr);
std::vector<uint64_t> read_uints(hid_t parent, const std::string& name);
std::string read_string(hid_t parent, const std::string& name);

void attr(hid_t obj, const std::string& name, double v);
void attr(hid_t obj, const std::string& name, int64_t v);
void attr(hid_t obj, const std::string& name, const std::string& v);
void attr(hid_t obj, const std::string& name, const std::vector<int64_t>& v);
void attr(hid_t obj, const std::string& name, const std::vector<double>& v);
void attr(hid_t obj, const std::string& name, const std::vector<std::string>& v);
// A scalar variable-length ASCII string attribute: the type H5MD's units module prescribes for `unit`
// and `system` (every other string this program writes is fixed-length).
void attr_vlstring(hid_t obj, const std::string& name, const std::string& v);
// A scalar object-reference attribute naming `target` in `file` (H5MD's particles_group).
void attr_object_ref(hid_t obj, const std::string& name, hid_t file, const std::string& target);
bool has_attr(hid_t obj, const std::string& name);
double attr_double(hid_t obj, const std::string& name);
int64_t attr_int(hid_t obj, const std::string& name);
std::string attr_string(hid_t obj, const std::string& name);

// An output HDF5 file. It is built in memory (HDF5's core driver, no backing store), so HDF5 itself
// never writes to the disk; commit() hands the finished image to output::StagedFile, which writes it
// to a unique temporary beside the target, flushes it to the disk and renames it into place. Any
// failure throws with the path and the reason, and leaves nothing under the target's name. The target
// is checked (output::check_target) when the file is opened, before the work that fills it.
class AtomicFile {
 public:
  explicit AtomicFile(const std::string& path);
  hid_t id() const { return file_.id(); }
  operator hid_t() const { return file_.id(); }
  const std::string& target() const { return target_; }
  void commit();
  // Writes the finished image to its temporary file; publish() then renames it into place.
  void stage();
  void publish();

 private:
  friend void commit_together(std::initializer_list<AtomicFile*> files);
  std::string target_;
  Handle file_;
  std::unique_ptr<output::StagedFile> staged_;
};

// All outputs of one command land together or not at all: each is staged, then all are renamed;
// a failed rename withdraws those already in place.
void commit_together(std::initializer_list<AtomicFile*> files);

}  // namespace silo::h5
