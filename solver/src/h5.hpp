// A thin RAII layer over the HDF5 C API: files, groups, datasets (chunked and compressed), attributes.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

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

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// Throws silo::RunError / InputError with the file name on failure.
Handle create_file(const std::string& path);
Handle open_file(const std::string& path);  // read-only; InputError if missing, truncated or not HDF5
Handle group(hid_t parent, const std::string& path);       // create (with parents)
Handle open_group(hid_t parent, const std::string& path);  // open existing
bool exists(hid_t parent, const std::string& path);

// Datasets: dims as given; chunked + deflate when larger than a few KiB.
void write(hid_t parent, const std::string& name, const std::vector<double>& v, const std::vector<hsize_t>& dims);
void write(hid_t parent, const std::string& name, const std::vector<int64_t>& v, const std::vector<hsize_t>& dims);
void write(hid_t parent, const std::string& name, const std::vector<uint64_t>& v, const std::vector<hsize_t>& dims);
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
bool has_attr(hid_t obj, const std::string& name);
double attr_double(hid_t obj, const std::string& name);
int64_t attr_int(hid_t obj, const std::string& name);
std::string attr_string(hid_t obj, const std::string& name);

// Write to path + ".tmp", then rename onto path: a failed or killed writer leaves nothing that looks finished.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();  // removes the temporary if commit() was not reached
  hid_t id() const { return file_.id(); }
  operator hid_t() const { return file_.id(); }
  void commit();

 private:
  std::string path_, tmp_;
  Handle file_;
  bool done_ = false;
};

}  // namespace silo::h5
