#include "readers/hdf5_recording.hpp"

#include <hdf5.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/format.hpp"

namespace railcm::readers {
namespace {

// An HDF5 identifier closed by its own H5?close when it goes out of scope.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

herr_t innermost(unsigned n, const H5E_error2_t* error, void* client) {
  if (n == 0 && error->desc) *static_cast<std::string*>(client) = error->desc;
  return 0;
}

// libhdf5's own reason for the last failure (the innermost of its error stack), then cleared.
std::string hdf5_reason() {
  std::string reason;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost, &reason);
  H5Eclear2(H5E_DEFAULT);
  return reason.empty() ? "unknown error" : reason;
}

Status failed(const std::string& what) { return Status::Error(what + " (libhdf5: " + hdf5_reason() + ")"); }

// The HDF5 signature at offset 0 or at a user block's end (512, 1024, 2048, ... bytes).
bool has_signature(const std::string& d) {
  static const char kSignature[] = "\x89HDF\r\n\x1a\n";
  for (size_t at = 0; at + 8 <= d.size(); at = at == 0 ? 512 : at * 2) {
    if (d.compare(at, 8, kSignature, 8) == 0) return true;
  }
  return false;
}

struct Element {
  hid_t standard;
  const char* name;
};

// Stored types whose every value a double holds exactly.
const Element* element_of(hid_t type) {
  static const Element kElements[] = {
      {H5T_STD_I8LE, "int8"},      {H5T_STD_I8BE, "int8"},      {H5T_STD_U8LE, "uint8"},
      {H5T_STD_U8BE, "uint8"},     {H5T_STD_I16LE, "int16"},    {H5T_STD_I16BE, "int16"},
      {H5T_STD_U16LE, "uint16"},   {H5T_STD_U16BE, "uint16"},   {H5T_STD_I32LE, "int32"},
      {H5T_STD_I32BE, "int32"},    {H5T_STD_U32LE, "uint32"},   {H5T_STD_U32BE, "uint32"},
      {H5T_IEEE_F32LE, "float32"}, {H5T_IEEE_F32BE, "float32"}, {H5T_IEEE_F64LE, "float64"},
      {H5T_IEEE_F64BE, "float64"}};
  for (const Element& e : kElements) {
    if (H5Tequal(type, e.standard) > 0) return &e;
  }
  return nullptr;
}

// Every component of the path must be a hard link: a soft link may point anywhere and an
// external link would open another file.
Status hard_links_only(hid_t file, const std::string& path) {
  if (path.empty() || path[0] != '/')
    return Status::Error("--dataset = " + quoted_excerpt(path) + " is not an absolute path such as /accel");
  size_t at = 1;
  while (at <= path.size()) {
    size_t next = path.find('/', at);
    if (next == std::string::npos) next = path.size();
    if (next == at) return Status::Error("--dataset = " + quoted_excerpt(path) + " has an empty component");
    const std::string prefix = path.substr(0, next);
    const htri_t exists = H5Lexists(file, prefix.c_str(), H5P_DEFAULT);
    if (exists <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return Status::Error("has no " + quoted_excerpt(prefix));
    }
    H5L_info_t info;
    if (H5Lget_info(file, prefix.c_str(), &info, H5P_DEFAULT) < 0)
      return failed("cannot read the link " + quoted_excerpt(prefix));
    if (info.type != H5L_TYPE_HARD) {
      return Status::Error("links " + quoted_excerpt(prefix) +
                           (info.type == H5L_TYPE_EXTERNAL ? " to another file" : " by name") +
                           ": only plain (hard) links are followed");
    }
    at = next + 1;
  }
  return Status::Ok();
}

struct RootScan {
  std::vector<std::string> datasets;
  int links = 0;
};

herr_t root_link(hid_t group, const char* name, const H5L_info_t* info, void* client) {
  auto* scan = static_cast<RootScan*>(client);
  if (++scan->links > 10000) return 1;  // a damaged group may claim any number of links
  if (info->type != H5L_TYPE_HARD) return 0;
  Handle object(H5Oopen(group, name, H5P_DEFAULT), H5Oclose);
  if (object.ok() && H5Iget_type(object.get()) == H5I_DATASET)
    scan->datasets.push_back(std::string("/") + name);
  H5Eclear2(H5E_DEFAULT);
  return 0;
}

Status only_root_dataset(hid_t file, std::string& path) {
  RootScan scan;
  if (H5Literate(file, H5_INDEX_NAME, H5_ITER_NATIVE, nullptr, root_link, &scan) < 0) {
    return failed("cannot list its root group");
  }
  if (scan.datasets.size() == 1) {
    path = scan.datasets[0];
    return Status::Ok();
  }
  if (scan.datasets.empty())
    return Status::Error("has no dataset at its root: --dataset names the recording's");
  std::string names;
  for (size_t i = 0; i < scan.datasets.size() && i < 5; ++i) names += (i ? ", " : "") + scan.datasets[i];
  return Status::Error("has " + std::to_string(scan.datasets.size()) + " datasets at its root (" + names +
                       (scan.datasets.size() > 5 ? ", ..." : "") + "): --dataset names the recording's");
}

Status storage_is_plain(hid_t dataset, const std::string& path) {
  Handle plist(H5Dget_create_plist(dataset), H5Pclose);
  if (!plist.ok()) return failed("cannot read how " + path + " is stored");
  const H5D_layout_t layout = H5Pget_layout(plist.get());
  if (layout != H5D_CONTIGUOUS && layout != H5D_CHUNKED && layout != H5D_COMPACT) {
    return Status::Error("stores " + path + " as a virtual dataset (from other files): not read");
  }
  const int external = H5Pget_external_count(plist.get());
  if (external != 0) return Status::Error("stores " + path + " in external files: not read");
  const int filters = H5Pget_nfilters(plist.get());
  if (filters < 0) return failed("cannot read the filters of " + path);
  for (int i = 0; i < filters; ++i) {
    unsigned flags = 0, config = 0;
    size_t n = 0;
    char name[64] = "";
    const H5Z_filter_t id = H5Pget_filter2(plist.get(), static_cast<unsigned>(i), &flags, &n, nullptr,
                                           sizeof name, name, &config);
    if (id != H5Z_FILTER_DEFLATE && id != H5Z_FILTER_SHUFFLE && id != H5Z_FILTER_FLETCHER32) {
      return Status::Error("compresses " + path + " with filter " + std::to_string(id) +
                           ": only deflate, shuffle and fletcher32 are read");
    }
  }
  return Status::Ok();
}

// A numeric scalar (or one-element) attribute `name` of `object`: false when there is none.
Status numeric_attribute(hid_t object, const std::string& where, const std::string& name, bool& found,
                         double& value) {
  found = false;
  const htri_t exists = H5Aexists(object, name.c_str());
  if (exists <= 0) {
    H5Eclear2(H5E_DEFAULT);
    return Status::Ok();
  }
  const std::string what = "attribute " + name + " of " + where;
  Handle attribute(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose);
  if (!attribute.ok()) return failed("cannot open the " + what);
  Handle space(H5Aget_space(attribute.get()), H5Sclose);
  Handle type(H5Aget_type(attribute.get()), H5Tclose);
  if (!space.ok() || !type.ok()) return failed("cannot read the " + what);
  const H5T_class_t cls = H5Tget_class(type.get());
  if (H5Sget_simple_extent_npoints(space.get()) != 1 || (cls != H5T_INTEGER && cls != H5T_FLOAT)) {
    return Status::Error("has an " + what + " that is not one number");
  }
  if (H5Aread(attribute.get(), H5T_NATIVE_DOUBLE, &value) < 0) return failed("cannot read the " + what);
  found = true;
  return Status::Ok();
}

// The rate from the dataset's attribute, else its groups', innermost first.
Status sampling_rate(hid_t file, const std::string& path, hid_t dataset, const ReadRequest& request,
                     ChannelSamples& out) {
  static const char* kUsual[] = {"fs", "fs_hz", "sample_rate", "sampling_rate", "SampleRate", "SamplingRate"};
  std::vector<std::string> names;
  if (!request.rate_attribute.empty()) {
    names.push_back(request.rate_attribute);
  } else {
    names.assign(std::begin(kUsual), std::end(kUsual));
  }
  std::string where = path;
  for (;;) {
    Handle group(where == path ? -1 : H5Oopen(file, where.c_str(), H5P_DEFAULT), H5Oclose);
    const hid_t object = where == path ? dataset : group.get();
    if (object < 0) return failed("cannot open " + where);
    for (const std::string& name : names) {
      bool found = false;
      double fs = 0;
      RAILCM_RETURN_IF_ERROR(numeric_attribute(object, where, name, found, fs));
      if (found) {
        out.has_fs = true;
        out.fs = fs;
        out.fs_from = "attribute " + name + " of " + where;
        return Status::Ok();
      }
    }
    if (where == "/") break;
    const size_t slash = where.rfind('/');
    where = slash == 0 ? "/" : where.substr(0, slash);
  }
  if (!request.rate_attribute.empty()) {
    return Status::Error("has no attribute " + quoted_excerpt(request.rate_attribute) + " on " + path +
                         " or a group above it");
  }
  return Status::Ok();
}

// libhdf5 reads storage never written as the fill value: a logger's unwritten dataset would
// pass for a recording of zeros. Chunks are counted (H5Dget_space_status compares the bytes
// stored with the uncompressed size, so a compressed dataset would look partly written).
Status fully_written(hid_t dataset, const std::string& path, int rank, const hsize_t* dims) {
  Handle plist(H5Dget_create_plist(dataset), H5Pclose);
  if (!plist.ok()) return failed("cannot read how " + path + " is stored");
  bool whole = false;
  if (H5Pget_layout(plist.get()) == H5D_CHUNKED) {
    hsize_t chunk[2] = {1, 1};
    Handle space(H5Dget_space(dataset), H5Sclose);  // 1.10 takes no H5S_ALL here
    hsize_t stored = 0;
    if (H5Pget_chunk(plist.get(), rank, chunk) != rank || chunk[0] < 1 || chunk[rank - 1] < 1 ||
        H5Dget_num_chunks(dataset, space.get(), &stored) < 0) {
      return failed("cannot count the chunks of " + path);
    }
    hsize_t expected = 1;
    for (int k = 0; k < rank; ++k) expected *= (dims[k] + chunk[k] - 1) / chunk[k];
    whole = stored == expected;
  } else {
    H5D_space_status_t allocated = H5D_SPACE_STATUS_ERROR;
    if (H5Dget_space_status(dataset, &allocated) < 0)
      return failed("cannot read how much of " + path + " is stored");
    whole = allocated == H5D_SPACE_STATUS_ALLOCATED;
  }
  if (!whole)
    return Status::Error("stores " + path +
                         " without data, or only in part: samples never written are not read");
  return Status::Ok();
}

}  // namespace

Status read_hdf5(const std::string& data, const ReadRequest& request, ChannelSamples& out) {
  // No error stacks printed on stderr (the reason goes into one message), and no filter plugin
  // loaded from disk for a filter a file names.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  H5PLset_loading_state(0);
  if (!has_signature(data)) return Status::Error("is not an HDF5 file (no HDF5 signature)");
  Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  // The core driver over a copy of the bytes already read: libhdf5 opens no file.
  if (!fapl.ok() || H5Pset_fapl_core(fapl.get(), 1 << 20, 0) < 0 ||
      H5Pset_file_image(fapl.get(), const_cast<char*>(data.data()), data.size()) < 0) {
    return failed("cannot be given to libhdf5");
  }
  // The core driver refuses an image whose name is an existing file: a name that cannot exist
  // (/dev/null is no directory) keeps it to the image.
  Handle file(H5Fopen("/dev/null/railcm-read-image", H5F_ACC_RDONLY, fapl.get()), H5Fclose);
  if (!file.ok()) return failed("is not a readable HDF5 file");
  std::string path = request.dataset;
  if (path.empty()) {
    RAILCM_RETURN_IF_ERROR(only_root_dataset(file.get(), path));
  } else {
    RAILCM_RETURN_IF_ERROR(hard_links_only(file.get(), path));
  }
  Handle dataset(H5Dopen2(file.get(), path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.ok()) return failed("has no dataset " + quoted_excerpt(path));
  RAILCM_RETURN_IF_ERROR(storage_is_plain(dataset.get(), path));
  Handle type(H5Dget_type(dataset.get()), H5Tclose);
  if (!type.ok()) return failed("cannot read the type of " + path);
  const Element* element = element_of(type.get());
  if (!element) {
    return Status::Error("stores " + path +
                         " as a type other than 8-, 16- or 32-bit integers or IEEE float32/float64");
  }
  Handle space(H5Dget_space(dataset.get()), H5Sclose);
  if (!space.ok()) return failed("cannot read the shape of " + path);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != 1 && rank != 2) {
    return Status::Error("stores " + path + " with " + std::to_string(rank) +
                         " dimensions: 1 (samples) or 2 (samples x channels) are read");
  }
  hsize_t dims[2] = {0, 1};
  if (H5Sget_simple_extent_dims(space.get(), dims, nullptr) < 0)
    return failed("cannot read the shape of " + path);
  if (dims[0] < 1) return Status::Error("stores no samples in " + path);
  if (dims[0] > static_cast<hsize_t>(kMaxRecordingSamples)) {
    return Status::TooLarge("stores " + path + ", which " +
                            over_recording_limit(static_cast<long long>(dims[0])));
  }
  if (dims[1] < 1 || dims[1] > static_cast<hsize_t>(kMaxChannels)) {
    return Status::Error("stores " + path + " with " + std::to_string(dims[1]) + " channels, not from 1 to " +
                         std::to_string(kMaxChannels));
  }
  const auto channels = static_cast<long long>(dims[1]);
  if (request.channel > channels) {
    return Status::Error("stores " + path + " with " + std::to_string(channels) + " channel" +
                         (channels > 1 ? "s" : "") + ": channel " + std::to_string(request.channel) +
                         " is not among them");
  }
  RAILCM_RETURN_IF_ERROR(fully_written(dataset.get(), path, rank, dims));
  const hsize_t start[2] = {0, static_cast<hsize_t>(request.channel - 1)};
  const hsize_t count[2] = {dims[0], 1};
  if (H5Sselect_hyperslab(space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr) < 0) {
    return failed("cannot select channel " + std::to_string(request.channel) + " of " + path);
  }
  Handle memory(H5Screate_simple(1, count, nullptr), H5Sclose);
  out.values.assign(static_cast<size_t>(dims[0]), 0.0);
  // Converted by libhdf5 to double: exact for every type element_of accepts.
  if (!memory.ok() || H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, memory.get(), space.get(), H5P_DEFAULT,
                              out.values.data()) < 0) {
    return failed("cannot read the samples of " + path);
  }
  out.type = element->name;
  out.channels = channels;
  return sampling_rate(file.get(), path, dataset.get(), request, out);
}

}  // namespace railcm::readers
