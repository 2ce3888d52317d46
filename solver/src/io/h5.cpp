#include "io/h5.hpp"

#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "base/errors.hpp"

namespace silo::h5 {

namespace {
std::string file_name(hid_t obj) {
  char buf[1024];
  ssize_t n = H5Fget_name(obj, buf, sizeof buf);
  return n > 0 ? std::string(buf) : std::string("<hdf5>");
}
[[noreturn]] void fail(hid_t obj, const std::string& what) {
  throw RunError(file_name(obj) + ": " + what);
}
[[noreturn]] void fail_read(hid_t obj, const std::string& what) {
  throw InputError(file_name(obj) + ": " + what);
}
struct Quiet {  // HDF5 prints its own error stack unless told not to; we report our own messages
  H5E_auto2_t fn;
  void* data;
  Quiet() {
    H5Eget_auto2(H5E_DEFAULT, &fn, &data);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~Quiet() { H5Eset_auto2(H5E_DEFAULT, fn, data); }
};
}  // namespace

Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0 && close_) close_(id_);
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
  }
  return *this;
}

Handle::~Handle() {
  if (id_ >= 0 && close_) close_(id_);
}

Handle open_file(const std::string& path) {
  if (!std::filesystem::exists(path)) throw InputError(path + ": no such file");
  Quiet q;
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw InputError(path + ": not a readable HDF5 file (truncated or corrupt?)");
  return Handle(f, H5Fclose);
}

std::vector<std::string> member_names(hid_t parent, const std::string& path) {
  Handle g = open_group(parent, path);
  std::vector<std::string> out;
  auto add = [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->push_back(name);
    return 0;
  };
  hsize_t idx = 0;
  H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, &idx, add, &out);
  return out;
}

bool exists(hid_t parent, const std::string& path) {
  Quiet q;
  // Check each component, as H5Lexists requires.
  size_t pos = 0;
  while (true) {
    size_t next = path.find('/', pos);
    std::string part = path.substr(0, next);
    if (!part.empty() && H5Lexists(parent, part.c_str(), H5P_DEFAULT) <= 0) return false;
    if (next == std::string::npos) return true;
    pos = next + 1;
  }
}

Handle group(hid_t parent, const std::string& path) {
  Quiet q;
  if (exists(parent, path)) return open_group(parent, path);
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE), gcpl = H5Pcreate(H5P_GROUP_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  H5Pset_obj_track_times(gcpl, 0);  // no clock in the file: the same run gives the same bytes
  hid_t g = H5Gcreate2(parent, path.c_str(), lcpl, gcpl, H5P_DEFAULT);
  H5Pclose(gcpl);
  H5Pclose(lcpl);
  if (g < 0) fail(parent, "cannot create group " + path);
  return Handle(g, H5Gclose);
}

Handle open_group(hid_t parent, const std::string& path) {
  Quiet q;
  hid_t g = H5Gopen2(parent, path.c_str(), H5P_DEFAULT);
  if (g < 0) fail_read(parent, "missing group " + path);
  return Handle(g, H5Gclose);
}

namespace {
template <class T>
void write_any(hid_t parent, const std::string& name, const std::vector<T>& v, const std::vector<hsize_t>& dims,
               hid_t type, const T* fill = nullptr) {
  Quiet q;
  hsize_t total = 1;
  for (auto d : dims) total *= d;
  if (total != v.size()) fail(parent, "internal: dataset " + name + " size mismatch");
  Handle space(H5Screate_simple((int)dims.size(), dims.data(), nullptr), H5Sclose);
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  // HDF5 stamps each dataset with the time it was made: without it, the same run gives the same bytes.
  if (H5Pset_obj_track_times(dcpl, 0) < 0) fail(parent, "cannot set up the storage of dataset " + name);
  if (fill && H5Pset_fill_value(dcpl, type, fill) < 0) fail(parent, "cannot set the fill value of dataset " + name);
  if (total > 0) {
    // Chunks of about 64k elements along the first axis (frames), whole along the others. Every
    // chunk carries a Fletcher-32 checksum, so that a flipped bit is refused on reading, naming the
    // dataset (HDF5 checks it in H5Dread).
    std::vector<hsize_t> chunk = dims;
    hsize_t row = total / std::max<hsize_t>(dims[0], 1);
    chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(dims[0], 65536 / std::max<hsize_t>(row, 1)));
    bool ok = H5Pset_chunk(dcpl, (int)dims.size(), chunk.data()) >= 0;
    if (total * sizeof(T) > 4096) ok = ok && H5Pset_shuffle(dcpl) >= 0 && H5Pset_deflate(dcpl, 4) >= 0;
    ok = ok && H5Pset_fletcher32(dcpl) >= 0;
    if (!ok) fail(parent, "cannot set up the storage of dataset " + name);
  }
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl, 1);
  Handle ds(H5Dcreate2(parent, name.c_str(), type, space, lcpl, dcpl, H5P_DEFAULT), H5Dclose);
  if (ds.id() < 0) fail(parent, "cannot create dataset " + name);
  if (total > 0 && H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    fail(parent, "cannot write dataset " + name);
}

template <class T>
std::vector<T> read_any(hid_t parent, const std::string& name, std::vector<hsize_t>* dims, hid_t type) {
  Quiet q;
  Handle ds(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds.id() < 0) fail_read(parent, "missing dataset " + name);
  Handle space(H5Dget_space(ds), H5Sclose);
  int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(std::max(rank, 0));
  H5Sget_simple_extent_dims(space, d.data(), nullptr);
  hsize_t total = 1;
  for (auto x : d) total *= x;
  std::vector<T> v(total);
  if (total > 0 && H5Dread(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    fail_read(parent, "cannot read dataset " + name + " (checksum mismatch or truncated file: the file is corrupt)");
  if (dims) *dims = d;
  return v;
}
}  // namespace

void write(hid_t p, const std::string& n, const std::vector<double>& v, const std::vector<hsize_t>& d) {
  write_any(p, n, v, d, H5T_NATIVE_DOUBLE);
}
void write(hid_t p, const std::string& n, const std::vector<int64_t>& v, const std::vector<hsize_t>& d) {
  write_any(p, n, v, d, H5T_NATIVE_INT64);
}
void write(hid_t p, const std::string& n, const std::vector<uint64_t>& v, const std::vector<hsize_t>& d) {
  write_any(p, n, v, d, H5T_NATIVE_UINT64);
}
void write_filled(hid_t p, const std::string& n, const std::vector<int64_t>& v, const std::vector<hsize_t>& d,
                  int64_t fill) {
  write_any(p, n, v, d, H5T_NATIVE_INT64, &fill);
}
void hard_link(hid_t loc, const std::string& target, const std::string& link) {
  Quiet q;
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl, 1);
  if (H5Lcreate_hard(loc, target.c_str(), loc, link.c_str(), lcpl, H5P_DEFAULT) < 0)
    fail(loc, "cannot link " + link + " to " + target);
}
std::vector<double> read_doubles(hid_t p, const std::string& n, std::vector<hsize_t>* d) {
  return read_any<double>(p, n, d, H5T_NATIVE_DOUBLE);
}
std::vector<int64_t> read_ints(hid_t p, const std::string& n, std::vector<hsize_t>* d) {
  return read_any<int64_t>(p, n, d, H5T_NATIVE_INT64);
}
std::vector<uint64_t> read_uints(hid_t p, const std::string& n) { return read_any<uint64_t>(p, n, nullptr, H5T_NATIVE_UINT64); }

namespace {
Handle string_type(size_t len) {
  hid_t t = H5Tcopy(H5T_C_S1);
  H5Tset_size(t, std::max<size_t>(len, 1));
  H5Tset_cset(t, H5T_CSET_UTF8);
  return Handle(t, H5Tclose);
}
}  // namespace

void write_string(hid_t parent, const std::string& name, const std::string& s) {
  Quiet q;
  Handle type = string_type(s.size());
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl, 1);
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_obj_track_times(dcpl, 0);
  Handle ds(H5Dcreate2(parent, name.c_str(), type, space, lcpl, dcpl, H5P_DEFAULT), H5Dclose);
  if (ds.id() < 0 || H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.empty() ? "" : s.data()) < 0)
    fail(parent, "cannot write " + name);
}

std::string read_string(hid_t parent, const std::string& name) {
  Quiet q;
  Handle ds(H5Dopen2(parent, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (ds.id() < 0) fail_read(parent, "missing dataset " + name);
  Handle type(H5Dget_type(ds), H5Tclose);
  if (H5Tget_class(type) != H5T_STRING || H5Tis_variable_str(type) > 0) fail_read(parent, name + ": not a fixed-length string");
  size_t len = H5Tget_size(type);
  std::string s(len, '\0');
  Handle mem = string_type(len);
  if (H5Dread(ds, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, s.data()) < 0) fail_read(parent, "cannot read " + name);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

namespace {
void attr_any(hid_t obj, const std::string& name, hid_t type, const void* data, hsize_t n, bool scalar) {
  Quiet q;
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  Handle space(scalar ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle a(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (a.id() < 0 || H5Awrite(a, type, data) < 0) throw RunError("cannot write attribute " + name);
}
}  // namespace

void attr(hid_t o, const std::string& n, double v) { attr_any(o, n, H5T_NATIVE_DOUBLE, &v, 1, true); }
void attr(hid_t o, const std::string& n, int64_t v) { attr_any(o, n, H5T_NATIVE_INT64, &v, 1, true); }
void attr(hid_t o, const std::string& n, const std::vector<int64_t>& v) {
  attr_any(o, n, H5T_NATIVE_INT64, v.data(), v.size(), false);
}
void attr(hid_t o, const std::string& n, const std::vector<double>& v) {
  attr_any(o, n, H5T_NATIVE_DOUBLE, v.data(), v.size(), false);
}
void attr(hid_t o, const std::string& n, const std::string& v) {
  Handle t = string_type(v.size());
  attr_any(o, n, t, v.empty() ? "" : v.data(), 1, true);
}
void attr(hid_t o, const std::string& n, const std::vector<std::string>& v) {
  size_t len = 1;
  for (auto& s : v) len = std::max(len, s.size());
  std::string buf(len * v.size(), '\0');
  for (size_t i = 0; i < v.size(); ++i) buf.replace(i * len, v[i].size(), v[i]);
  Handle t = string_type(len);
  attr_any(o, n, t, buf.data(), v.size(), false);
}

void attr_vlstring(hid_t o, const std::string& n, const std::string& v) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  if (t.id() < 0 || H5Tset_size(t, H5T_VARIABLE) < 0 || H5Tset_cset(t, H5T_CSET_ASCII) < 0)
    throw RunError("cannot make the string type of attribute " + n);
  const char* p = v.c_str();
  attr_any(o, n, t, &p, 1, true);
}

void attr_object_ref(hid_t o, const std::string& n, hid_t file, const std::string& target) {
  hobj_ref_t ref;
  if (H5Rcreate(&ref, file, target.c_str(), H5R_OBJECT, -1) < 0)
    throw RunError("cannot make a reference to " + target + " for attribute " + n);
  attr_any(o, n, H5T_STD_REF_OBJ, &ref, 1, true);
}

bool has_attr(hid_t o, const std::string& n) {
  Quiet q;
  return H5Aexists(o, n.c_str()) > 0;
}

namespace {
Handle open_attr(hid_t o, const std::string& n) {
  Quiet q;
  hid_t a = H5Aopen(o, n.c_str(), H5P_DEFAULT);
  if (a < 0) fail_read(o, "missing attribute " + n);
  return Handle(a, H5Aclose);
}
}  // namespace

double attr_double(hid_t o, const std::string& n) {
  Handle a = open_attr(o, n);
  double v;
  if (H5Aread(a, H5T_NATIVE_DOUBLE, &v) < 0) fail_read(o, "cannot read attribute " + n);
  return v;
}
int64_t attr_int(hid_t o, const std::string& n) {
  Handle a = open_attr(o, n);
  int64_t v;
  if (H5Aread(a, H5T_NATIVE_INT64, &v) < 0) fail_read(o, "cannot read attribute " + n);
  return v;
}
std::string attr_string(hid_t o, const std::string& n) {
  Handle a = open_attr(o, n);
  Handle type(H5Aget_type(a), H5Tclose);
  if (H5Tget_class(type) != H5T_STRING) fail_read(o, "attribute " + n + " is not a string");
  size_t len = H5Tget_size(type);
  std::string s(len, '\0');
  Handle mem = string_type(len);
  if (H5Aread(a, mem, s.data()) < 0) fail_read(o, "cannot read attribute " + n);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

AtomicFile::AtomicFile(const std::string& path) : target_(output::check_target(path)) {
  Quiet q;
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (fapl.id() < 0 || H5Pset_fapl_core(fapl, 1 << 20, 0) < 0) throw RunError(path + ": cannot set up an in-memory HDF5 file");
  hid_t f = H5Fcreate(target_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
  if (f < 0) throw RunError(path + ": cannot create an in-memory HDF5 file");
  file_ = Handle(f, H5Fclose);
}

void AtomicFile::stage() {
  Quiet q;
  if (H5Fflush(file_, H5F_SCOPE_GLOBAL) < 0) throw RunError(target_ + ": cannot finish the HDF5 file in memory");
  const ssize_t size = H5Fget_file_image(file_, nullptr, 0);
  std::vector<char> image(size > 0 ? (size_t)size : 0);
  if (size <= 0 || H5Fget_file_image(file_, image.data(), image.size()) != size)
    throw RunError(target_ + ": cannot take the image of the finished HDF5 file");
  const hid_t f = file_.release();
  if (H5Fclose(f) < 0) throw RunError(target_ + ": cannot close the HDF5 file in memory");
  staged_ = std::make_unique<output::StagedFile>(target_, image.data(), image.size());
}

void AtomicFile::publish() { staged_->publish(); }

void AtomicFile::commit() {
  stage();
  publish();
}

void commit_together(std::initializer_list<AtomicFile*> files) {
  for (AtomicFile* f : files) f->stage();
  // The outputs they replace go first: a writer stopped between two renames then leaves the new
  // first output without a second, never beside the second of an older run (docs/reliability.md).
  for (AtomicFile* f : files) ::unlink(f->target().c_str());
  std::vector<AtomicFile*> done;
  try {
    for (AtomicFile* f : files) {
      if (!done.empty()) output::fault_point("between-renames");
      f->publish();
      done.push_back(f);
    }
  } catch (...) {
    for (AtomicFile* f : done) f->staged_->withdraw();
    throw;
  }
}

}  // namespace silo::h5
