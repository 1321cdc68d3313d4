// railcm-test-hdf5: writes an HDF5 file from values a test chose, so that the test knows every
// sample railcm-read must give back. Commands, applied in order:
//   dataset PATH TYPE ROWS COLUMNS RAW [deflate]  values from the file RAW (little-endian TYPE,
//                                                 row after row); COLUMNS 0: a 1-D dataset
//   unwritten PATH TYPE ROWS                      a 1-D dataset created and never written
//   attr PATH NAME TYPE VALUE                     a scalar attribute on the object PATH
//   elink PATH FILE TARGET                        an external link (to another file)
//   slink PATH TARGET                             a soft link
// TYPE: i8 u8 i16 u16 i32 u32 i64 f32 f64, stored big-endian with the suffix be; attributes
// also take str. Groups on a path are made as needed.
#include <hdf5.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace {

[[noreturn]] void die(const std::string& message) {
  std::fprintf(stderr, "railcm-test-hdf5: %s\n", message.c_str());
  std::exit(2);
}

void check(herr_t rc, const std::string& what) {
  if (rc < 0) die("cannot " + what);
}

struct Types {
  hid_t file;    // as stored
  hid_t memory;  // as in RAW: little-endian
  size_t size;
};

Types types_of(std::string name) {
  const bool be = name.size() > 2 && name.compare(name.size() - 2, 2, "be") == 0;
  if (be) name.resize(name.size() - 2);
  struct Row {
    const char* name;
    hid_t le, be;
    size_t size;
  };
  const Row rows[] = {{"i8", H5T_STD_I8LE, H5T_STD_I8BE, 1},     {"u8", H5T_STD_U8LE, H5T_STD_U8BE, 1},
                      {"i16", H5T_STD_I16LE, H5T_STD_I16BE, 2},  {"u16", H5T_STD_U16LE, H5T_STD_U16BE, 2},
                      {"i32", H5T_STD_I32LE, H5T_STD_I32BE, 4},  {"u32", H5T_STD_U32LE, H5T_STD_U32BE, 4},
                      {"i64", H5T_STD_I64LE, H5T_STD_I64BE, 8},  {"f32", H5T_IEEE_F32LE, H5T_IEEE_F32BE, 4},
                      {"f64", H5T_IEEE_F64LE, H5T_IEEE_F64BE, 8}};
  for (const Row& r : rows) {
    if (name == r.name) return {be ? r.be : r.le, r.le, r.size};
  }
  die("unknown type " + name);
}

hid_t intermediate_groups() {
  const hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  check(H5Pset_create_intermediate_group(lcpl, 1), "set intermediate groups");
  return lcpl;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) die("usage: railcm-test-hdf5 OUT.h5 COMMAND...");
  const hid_t file = H5Fcreate(argv[1], H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) die(std::string("cannot create ") + argv[1]);
  const hid_t lcpl = intermediate_groups();
  for (int i = 2; i < argc;) {
    const std::string command = argv[i];
    const auto arg = [&](int k) -> std::string {
      if (i + k >= argc) die(command + " needs more arguments");
      return argv[i + k];
    };
    if (command == "dataset") {
      const std::string path = arg(1);
      const Types t = types_of(arg(2));
      const hsize_t rows = std::stoull(arg(3)), columns = std::stoull(arg(4));
      std::ifstream raw(arg(5), std::ios::binary);
      const std::vector<char> values((std::istreambuf_iterator<char>(raw)), std::istreambuf_iterator<char>());
      const hsize_t dims[2] = {rows, columns};
      const int rank = columns == 0 ? 1 : 2;
      if (values.size() != rows * (columns ? columns : 1) * t.size) die(path + ": RAW has the wrong length");
      const bool deflate = i + 6 < argc && std::string(argv[i + 6]) == "deflate";
      const hid_t space = H5Screate_simple(rank, dims, nullptr);
      const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
      if (deflate) {
        const hsize_t chunk[2] = {rows < 1000 ? rows : 1000, columns ? columns : 1};
        check(H5Pset_chunk(dcpl, rank, chunk), "chunk");
        check(H5Pset_shuffle(dcpl), "shuffle");
        check(H5Pset_deflate(dcpl, 6), "deflate");
      }
      const hid_t ds = H5Dcreate2(file, path.c_str(), t.file, space, lcpl, dcpl, H5P_DEFAULT);
      if (ds < 0) die("cannot create " + path);
      check(H5Dwrite(ds, t.memory, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), "write " + path);
      H5Dclose(ds);
      H5Pclose(dcpl);
      H5Sclose(space);
      i += deflate ? 7 : 6;
    } else if (command == "unwritten") {
      const hsize_t rows = std::stoull(arg(3));
      const hid_t space = H5Screate_simple(1, &rows, nullptr);
      const hid_t ds = H5Dcreate2(file, arg(1).c_str(), types_of(arg(2)).file, space, lcpl, H5P_DEFAULT,
                                  H5P_DEFAULT);
      if (ds < 0) die("cannot create " + arg(1));
      H5Dclose(ds);
      H5Sclose(space);
      i += 4;
    } else if (command == "attr") {
      const std::string path = arg(1), name = arg(2), type = arg(3), value = arg(4);
      const hid_t object = H5Oopen(file, path.c_str(), H5P_DEFAULT);
      if (object < 0) die("no object " + path);
      const hid_t space = H5Screate(H5S_SCALAR);
      if (type == "str") {
        const hid_t st = H5Tcopy(H5T_C_S1);
        check(H5Tset_size(st, value.size() + 1), "string size");
        const hid_t a = H5Acreate2(object, name.c_str(), st, space, H5P_DEFAULT, H5P_DEFAULT);
        check(H5Awrite(a, st, value.c_str()), "write attribute " + name);
        H5Aclose(a);
        H5Tclose(st);
      } else {
        const Types t = types_of(type);
        const double v = std::strtod(value.c_str(), nullptr);
        const hid_t a = H5Acreate2(object, name.c_str(), t.file, space, H5P_DEFAULT, H5P_DEFAULT);
        check(H5Awrite(a, H5T_NATIVE_DOUBLE, &v), "write attribute " + name);
        H5Aclose(a);
      }
      H5Sclose(space);
      H5Oclose(object);
      i += 5;
    } else if (command == "elink") {
      check(H5Lcreate_external(arg(2).c_str(), arg(3).c_str(), file, arg(1).c_str(), lcpl, H5P_DEFAULT),
            "elink");
      i += 4;
    } else if (command == "slink") {
      check(H5Lcreate_soft(arg(2).c_str(), file, arg(1).c_str(), lcpl, H5P_DEFAULT), "slink");
      i += 3;
    } else {
      die("unknown command " + command);
    }
  }
  H5Pclose(lcpl);
  if (H5Fclose(file) < 0) die("cannot close the file");
  return 0;
}
