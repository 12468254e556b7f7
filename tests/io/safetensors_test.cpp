// safetensors reading/writing: round trips of every dtype, the golden files, one test per
// corruption class (built as byte buffers in memory), and the atomic writer.
#include "io/safetensors.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "io/atomic_file.hpp"
#include "model/config.hpp"

namespace cwm::io {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using nlohmann::json;

// A safetensors byte buffer from a raw header text and raw data bytes (no validation: the
// point is to feed parse() arbitrary, possibly broken, headers).
std::vector<std::byte> make_buffer(const std::string& header, const std::vector<std::byte>& data = {},
                                   uint64_t declared_len = std::numeric_limits<uint64_t>::max()) {
  const uint64_t n = declared_len == std::numeric_limits<uint64_t>::max() ? header.size() : declared_len;
  std::vector<std::byte> out(8);
  std::memcpy(out.data(), &n, 8);
  for (char c : header) out.push_back(static_cast<std::byte>(c));
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

std::vector<std::byte> zeros(size_t n) { return std::vector<std::byte>(n, std::byte{0}); }

// parse() must throw InputError whose message names the buffer and contains `needle`, on one line.
void expect_rejected(const std::vector<std::byte>& bytes, const std::string& needle) {
  try {
    parse(bytes, "buf.safetensors");
    ADD_FAILURE() << "accepted a buffer that should fail with: " << needle;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_THAT(msg, HasSubstr("buf.safetensors")) << msg;
    EXPECT_THAT(msg, HasSubstr(needle)) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

// A one-tensor header "x": F64 [1] at `offsets`, data of `data_bytes` zero bytes.
std::vector<std::byte> one_tensor(const std::string& entry, size_t data_bytes = 8) {
  return make_buffer(R"({"x": )" + entry + "}", zeros(data_bytes));
}

bool same_bits(const Tensor& a, const Tensor& b) {
  return a.dtype == b.dtype && a.shape == b.shape && a.bytes == b.bytes;
}

// A fresh directory per test, removed afterwards.
class SafetensorsFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("cwm_safetensors_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

File sample_file() {
  File f;
  f.tensors["b.f64"] = Tensor::from_doubles(DType::F64, {2, 3}, {1.0, -2.5, 0.0, -0.0, 1e-300, 1e300});
  f.tensors["a.f32"] = Tensor::from_doubles(DType::F32, {3}, {0.5f, -1.25f, 3.0e38f});
  f.tensors["c.i64"] = Tensor::from_int64(DType::I64, {2, 2},
                                          {std::numeric_limits<int64_t>::min(), -1, 0,
                                           std::numeric_limits<int64_t>::max()});
  f.tensors["d.u8"] = Tensor::from_int64(DType::U8, {4}, {0, 1, 128, 255});
  f.tensors["e.bool"] = Tensor::from_int64(DType::BOOL, {1, 3}, {1, 0, 1});
  f.tensors["f.scalar"] = Tensor::from_doubles(DType::F64, {}, {42.0});
  f.tensors["g.empty"] = Tensor::from_doubles(DType::F64, {0, 3}, {});
  f.metadata["config"] = R"({"latent_dim": 3})";
  f.metadata["note"] = "ünïcode ✓";
  return f;
}

// ---------------------------------------------------------------- dtypes and round trips

TEST(Safetensors, DtypeNamesAndSizes) {
  EXPECT_EQ(dtype_name(DType::F64), "F64");
  EXPECT_EQ(dtype_name(DType::BOOL), "BOOL");
  EXPECT_EQ(dtype_size(DType::F64), 8u);
  EXPECT_EQ(dtype_size(DType::F32), 4u);
  EXPECT_EQ(dtype_size(DType::I64), 8u);
  EXPECT_EQ(dtype_size(DType::U8), 1u);
  EXPECT_EQ(dtype_size(DType::BOOL), 1u);
  EXPECT_EQ(shape_string({4, 3}), "[4, 3]");
  EXPECT_EQ(shape_string({}), "[]");
}

TEST(Safetensors, RoundTripEveryDtype) {
  const File f = sample_file();
  const std::vector<std::byte> bytes = serialize(f);
  const File g = parse(bytes, "memory");
  ASSERT_EQ(g.tensors.size(), f.tensors.size());
  for (const auto& [name, t] : f.tensors) {
    ASSERT_TRUE(g.has(name)) << name;
    EXPECT_TRUE(same_bits(t, g.at(name))) << name;
  }
  EXPECT_EQ(g.metadata, f.metadata);
  EXPECT_EQ(g.source, "memory");

  EXPECT_EQ(g.at("b.f64").to_doubles(), (std::vector<double>{1.0, -2.5, 0.0, -0.0, 1e-300, 1e300}));
  EXPECT_TRUE(std::signbit(g.at("b.f64").to_doubles()[3]));
  EXPECT_EQ(g.at("a.f32").to_doubles(), (std::vector<double>{0.5, -1.25, static_cast<double>(3.0e38f)}));
  EXPECT_EQ(g.at("c.i64").to_int64(), (std::vector<int64_t>{std::numeric_limits<int64_t>::min(), -1, 0,
                                                            std::numeric_limits<int64_t>::max()}));
  EXPECT_EQ(g.at("d.u8").to_int64(), (std::vector<int64_t>{0, 1, 128, 255}));
  EXPECT_EQ(g.at("d.u8").to_doubles(), (std::vector<double>{0, 1, 128, 255}));
  EXPECT_EQ(g.at("e.bool").to_int64(), (std::vector<int64_t>{1, 0, 1}));
  EXPECT_EQ(g.at("e.bool").to_doubles(), (std::vector<double>{1, 0, 1}));
  EXPECT_EQ(g.at("f.scalar").numel(), 1);
  EXPECT_EQ(g.at("f.scalar").to_doubles(), std::vector<double>{42.0});
  EXPECT_EQ(g.at("g.empty").numel(), 0);
  EXPECT_TRUE(g.at("g.empty").bytes.empty());
  // Serializing what was parsed reproduces the bytes exactly.
  EXPECT_EQ(serialize(g), bytes);
}

TEST(Safetensors, NonFiniteFloatsSurviveBitForBit) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  File f;
  f.tensors["f64"] = Tensor::from_doubles(DType::F64, {3}, {nan, inf, -inf});
  f.tensors["f32"] = Tensor::from_doubles(DType::F32, {3}, {nan, inf, -inf});
  const File g = parse(serialize(f), "memory");
  for (const char* name : {"f64", "f32"}) {
    EXPECT_TRUE(same_bits(f.at(name), g.at(name))) << name;
    const auto v = g.at(name).to_doubles();
    EXPECT_TRUE(std::isnan(v[0]));
    EXPECT_EQ(v[1], inf);
    EXPECT_EQ(v[2], -inf);
  }
}

TEST(Safetensors, SerializeSortsByNameAlignsAndPadsTheHeader) {
  const std::vector<std::byte> bytes = serialize(sample_file());
  uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  EXPECT_EQ(n % 8, 0u);
  const std::string header(reinterpret_cast<const char*>(bytes.data() + 8), n);
  const size_t last = header.find_last_not_of(' ');
  ASSERT_NE(last, std::string::npos);
  EXPECT_EQ(header[last], '}');
  EXPECT_LT(header.size() - last - 1, 8u);  // at most 7 spaces of padding

  const json j = json::parse(header);
  EXPECT_EQ(j.at("__metadata__").at("config"), R"({"latent_dim": 3})");
  // Data laid out in name order, back to back, filling the buffer.
  uint64_t expected_begin = 0;
  for (const char* name : {"a.f32", "b.f64", "c.i64", "d.u8", "e.bool", "f.scalar", "g.empty"}) {
    const auto off = j.at(name).at("data_offsets");
    EXPECT_EQ(off[0].get<uint64_t>(), expected_begin) << name;
    expected_begin = off[1].get<uint64_t>();
  }
  EXPECT_EQ(8 + n + expected_begin, bytes.size());
}

TEST(Safetensors, NoMetadataKeyWhenMetadataEmpty) {
  File f;
  f.tensors["x"] = Tensor::from_doubles(DType::F64, {1}, {1.0});
  const auto bytes = serialize(f);
  uint64_t n = 0;
  std::memcpy(&n, bytes.data(), 8);
  const json j = json::parse(std::string(reinterpret_cast<const char*>(bytes.data() + 8), n));
  EXPECT_FALSE(j.contains("__metadata__"));
  EXPECT_TRUE(parse(bytes, "m").metadata.empty());
}

TEST(Safetensors, SerializeRejectsInconsistentTensorsAndReservedName) {
  File f;
  f.tensors["bad"] = Tensor{DType::F64, {2}, zeros(8)};
  EXPECT_THROW(serialize(f), InputError);
  File g;
  g.tensors["__metadata__"] = Tensor::from_doubles(DType::F64, {1}, {1.0});
  EXPECT_THROW(serialize(g), InputError);
  // Names and metadata must be valid UTF-8, or the header could not be read back.
  File h;
  h.tensors["bad\xff"] = Tensor::from_doubles(DType::F64, {1}, {1.0});
  EXPECT_THROW(serialize(h), InputError);
  File m;
  m.metadata["note"] = "\xc0\xaf";
  EXPECT_THROW(serialize(m), InputError);
}

TEST(Safetensors, FromDoublesRejectsUnrepresentableValues) {
  EXPECT_THROW(Tensor::from_doubles(DType::I64, {1}, {0.5}), InputError);
  EXPECT_THROW(Tensor::from_doubles(DType::I64, {1}, {9.3e18}), InputError);
  EXPECT_THROW(Tensor::from_doubles(DType::U8, {1}, {256}), InputError);
  EXPECT_THROW(Tensor::from_doubles(DType::U8, {1}, {-1}), InputError);
  EXPECT_THROW(Tensor::from_doubles(DType::BOOL, {1}, {2}), InputError);
  EXPECT_THROW(Tensor::from_doubles(DType::BOOL, {1}, {std::nan("")}), InputError);
  EXPECT_THROW(Tensor::from_doubles(DType::F64, {2, 2}, {1, 2, 3}), InputError);
  EXPECT_THROW(Tensor::from_doubles(DType::F64, {-1}, {}), InputError);
  EXPECT_EQ(Tensor::from_doubles(DType::I64, {2}, {-3, 7}).to_int64(), (std::vector<int64_t>{-3, 7}));
  EXPECT_EQ(Tensor::from_doubles(DType::BOOL, {2}, {1, 0}).to_int64(), (std::vector<int64_t>{1, 0}));
}

TEST(Safetensors, FromInt64RejectsFloatDtypesAndOutOfRange) {
  EXPECT_THROW(Tensor::from_int64(DType::F64, {1}, {1}), InputError);
  EXPECT_THROW(Tensor::from_int64(DType::U8, {1}, {256}), InputError);
  EXPECT_THROW(Tensor::from_int64(DType::BOOL, {1}, {-1}), InputError);
  EXPECT_THROW(Tensor::from_int64(DType::I64, {3}, {1, 2}), InputError);
  EXPECT_THROW(Tensor::from_doubles(DType::F64, {2}, {1, 2}).to_int64(), InputError);
}

TEST(Safetensors, AsMatrixChecksShapeAndConvertsFloatDtypes) {
  const Tensor f32 = Tensor::from_doubles(DType::F32, {2, 3}, {1, 2, 3, 4, 5, 6.5});
  const Mat<double> m = as_matrix(f32, "w", {2, 3});
  ASSERT_EQ(m.rows(), 2);
  ASSERT_EQ(m.cols(), 3);
  EXPECT_EQ(m(0, 2), 3.0);
  EXPECT_EQ(m(1, 0), 4.0);
  EXPECT_EQ(m(1, 2), 6.5);

  // Rows are shape[0]; the remaining dimensions are flattened into columns.
  const Tensor t3 = Tensor::from_doubles(DType::F64, {2, 2, 2}, {0, 1, 2, 3, 4, 5, 6, 7});
  const Mat<double> m3 = as_matrix(t3, "t3", {2, 2, 2});
  EXPECT_EQ(m3.rows(), 2);
  EXPECT_EQ(m3.cols(), 4);
  EXPECT_EQ(m3(1, 1), 5.0);
  const Mat<double> s = as_matrix(Tensor::from_doubles(DType::F64, {}, {7}), "s", {});
  EXPECT_EQ(s.rows(), 1);
  EXPECT_EQ(s.cols(), 1);
  EXPECT_EQ(s(0, 0), 7.0);
  const Mat<double> v = as_matrix(Tensor::from_doubles(DType::F64, {3}, {1, 2, 3}), "v", {3});
  EXPECT_EQ(v.rows(), 3);
  EXPECT_EQ(v.cols(), 1);

  try {
    as_matrix(f32, "encoder.weight", {3, 2});
    ADD_FAILURE() << "shape mismatch accepted";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("encoder.weight"));
    EXPECT_THAT(e.what(), HasSubstr("[2, 3]"));
    EXPECT_THAT(e.what(), HasSubstr("[3, 2]"));
  }
  EXPECT_THROW(as_matrix(Tensor::from_int64(DType::I64, {2}, {1, 2}), "i", {2}), InputError);
}

TEST(Safetensors, FromMatrixRoundTrip) {
  Mat<double> m(2, 3);
  m << 1, 2, 3, 4, 5, 6;
  const Tensor t = from_matrix(m, {2, 3});
  EXPECT_EQ(t.dtype, DType::F64);
  EXPECT_EQ(t.to_doubles(), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(as_matrix(t, "m", {2, 3}), m);
  const Tensor t32 = from_matrix(m, {6}, DType::F32);
  EXPECT_EQ(t32.bytes.size(), 24u);
  EXPECT_THROW(from_matrix(m, {2, 2}), InputError);
}

TEST(Safetensors, AtNamesTheTensorAndTheFile) {
  const File f = parse(serialize(sample_file()), "weights.safetensors");
  try {
    f.at("missing.weight");
    ADD_FAILURE() << "missing tensor found";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr("missing.weight"));
    EXPECT_THAT(e.what(), HasSubstr("weights.safetensors"));
  }
}

TEST(Safetensors, AcceptsPaddedHeaderAndZeroLengthTensors) {
  // Trailing spaces after the JSON object, and an empty tensor sitting inside another's range.
  const auto bytes = make_buffer(
      R"({"a": {"dtype": "F64", "shape": [1], "data_offsets": [0, 8]},)"
      R"( "e": {"dtype": "U8", "shape": [0], "data_offsets": [4, 4]}}     )",
      zeros(8));
  const File f = parse(bytes, "m");
  EXPECT_EQ(f.at("a").to_doubles(), std::vector<double>{0.0});
  EXPECT_EQ(f.at("e").numel(), 0);
}

// ---------------------------------------------------------------- golden files

std::vector<fs::path> golden_files() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(CWM_GOLDEN_DIR))
    if (e.path().extension() == ".safetensors") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

TEST(SafetensorsGolden, EveryGoldenFileReadsAndRoundTrips) {
  const auto files = golden_files();
  ASSERT_EQ(files.size(), 8u);  // 4 cases x {weights, io}
  for (const auto& path : files) {
    SCOPED_TRACE(path.string());
    const File f = read(path.string());
    EXPECT_FALSE(f.tensors.empty());
    ASSERT_TRUE(f.metadata.count("config"));
    const ModelConfig c = parse_config_text(f.metadata.at("config"), path.string());
    EXPECT_GE(c.latent_dim, 1);
    for (const auto& [name, t] : f.tensors) {
      EXPECT_EQ(t.bytes.size(), static_cast<size_t>(t.numel()) * dtype_size(t.dtype)) << name;
      EXPECT_TRUE(t.dtype == DType::F64 || t.dtype == DType::I64 || t.dtype == DType::U8) << name;
    }
    const File g = parse(serialize(f), "reserialized");
    EXPECT_EQ(g.metadata, f.metadata);
    ASSERT_EQ(g.tensors.size(), f.tensors.size());
    for (const auto& [name, t] : f.tensors) EXPECT_TRUE(same_bits(t, g.at(name))) << name;
  }
}

TEST(SafetensorsGolden, TinyKnownShapesAndConfig) {
  const std::string dir = CWM_GOLDEN_DIR;
  const File io = read(dir + "/tiny.io.safetensors");
  EXPECT_EQ(io.source, dir + "/tiny.io.safetensors");
  const Tensor& z0 = io.at("input.z0");
  EXPECT_EQ(z0.dtype, DType::F64);
  EXPECT_EQ(z0.shape, (std::vector<int64_t>{4, 3}));
  const Mat<double> z = as_matrix(z0, "input.z0", {4, 3});
  for (Index i = 0; i < z.rows(); ++i) EXPECT_LT(z.row(i).norm(), 1.0);  // points in the ball

  const Tensor& jumped = io.at("output.jumped");
  EXPECT_EQ(jumped.dtype, DType::U8);
  for (int64_t v : jumped.to_int64()) EXPECT_TRUE(v == 0 || v == 1);
  EXPECT_EQ(io.at("output.energy_var").shape, std::vector<int64_t>{1});
  EXPECT_EQ(io.at("input.noise").shape.size(), 4u);

  const ModelConfig c = parse_config_text(io.metadata.at("config"), "tiny io config");
  EXPECT_EQ(c.latent_dim, 3);
  EXPECT_EQ(c.action_dim, 2);
  EXPECT_EQ(c.num_charts, 3);
  EXPECT_EQ(c.d_model, 8);
  EXPECT_EQ(c.dt, 0.05);
  EXPECT_EQ(c.n_refine_steps, 2);
  EXPECT_TRUE(c.use_boris);
  EXPECT_TRUE(c.use_jump);
  EXPECT_TRUE(io.metadata.count("loss_config"));

  const File w = read(dir + "/tiny.weights.safetensors");
  EXPECT_EQ(w.at("chart_predictor.action_tok.weight").shape, (std::vector<int64_t>{2, 8}));
  EXPECT_EQ(parse_config_text(w.metadata.at("config"), "tiny weights config").latent_dim, 3);
}

TEST(SafetensorsGolden, DefaultAndPlainConfigs) {
  const std::string dir = CWM_GOLDEN_DIR;
  const ModelConfig d = parse_config_text(read(dir + "/default.weights.safetensors").metadata.at("config"), "d");
  EXPECT_EQ(d.latent_dim, 16);
  EXPECT_EQ(d.action_dim, 6);
  EXPECT_EQ(d.num_charts, 8);
  EXPECT_EQ(d.d_model, 32);
  const ModelConfig p = parse_config_text(read(dir + "/plain.weights.safetensors").metadata.at("config"), "p");
  EXPECT_FALSE(p.use_boris);
  EXPECT_FALSE(p.use_jump);
  EXPECT_EQ(p.min_length, 0.0);
}

// ---------------------------------------------------------------- corruption classes

TEST_F(SafetensorsFiles, RejectsUnreadableFiles) {
  EXPECT_THROW(read((dir_ / "does_not_exist.safetensors").string()), InputError);
  try {
    read(dir_.string());
    ADD_FAILURE() << "read a directory";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(dir_.string()));
  }
}

TEST(SafetensorsCorrupt, RejectsFileShorterThanEightBytes) {
  expect_rejected({}, "shorter than the 8-byte header length");
  expect_rejected(zeros(7), "shorter than the 8-byte header length");
}

TEST(SafetensorsCorrupt, RejectsHeaderLengthLargerThanFile) {
  expect_rejected(make_buffer("{}", {}, 3), "header length 3 exceeds");
  expect_rejected(make_buffer("{}", {}, 1u << 30), "exceeds");
  // 8 + N would overflow a u64: must not wrap round to a small length.
  expect_rejected(make_buffer("{}", {}, std::numeric_limits<uint64_t>::max() - 3), "exceeds");
}

TEST(SafetensorsCorrupt, RejectsInvalidUtf8Header) {
  expect_rejected(make_buffer("{\"x\xff\": 1}"), "not valid UTF-8");
  expect_rejected(make_buffer("{\"\xc0\xaf\": 1}"), "not valid UTF-8");          // overlong '/'
  expect_rejected(make_buffer("{\"\xed\xa0\x80\": 1}"), "not valid UTF-8");      // surrogate
  expect_rejected(make_buffer("{\"\xf4\x90\x80\x80\": 1}"), "not valid UTF-8");  // > U+10FFFF
  expect_rejected(make_buffer("{}\xe2\x82"), "not valid UTF-8");                 // truncated at end
  // Valid multi-byte UTF-8 in names and metadata passes.
  const File f = parse(make_buffer("{\"__metadata__\": {\"\xc3\xa9\": \"\xe2\x9c\x93\xf0\x9f\x98\x80\"}}"), "m");
  EXPECT_EQ(f.metadata.at("\xc3\xa9"), "\xe2\x9c\x93\xf0\x9f\x98\x80");
}

TEST(SafetensorsCorrupt, RejectsHeaderThatIsNotAJsonObject) {
  expect_rejected(make_buffer("[1, 2]"), "not a JSON object");
  expect_rejected(make_buffer("\"text\""), "not a JSON object");
  expect_rejected(make_buffer("{\"x\": "), "not valid JSON");
  expect_rejected(make_buffer(""), "not valid JSON");
  expect_rejected(make_buffer("{} {}"), "not valid JSON");
}

TEST(SafetensorsCorrupt, RejectsDuplicateKeys) {
  const std::string e = R"({"dtype": "U8", "shape": [1], "data_offsets": [0, 1]})";
  expect_rejected(make_buffer(R"({"x": )" + e + R"(, "x": )" + e + "}", zeros(1)), "duplicate key \"x\"");
}

TEST(SafetensorsCorrupt, RejectsEntriesWithMissingFieldsOrWrongTypes) {
  expect_rejected(one_tensor(R"({"shape": [1], "data_offsets": [0, 8]})"), "missing field \"dtype\"");
  expect_rejected(one_tensor(R"({"dtype": "F64", "data_offsets": [0, 8]})"), "missing field \"shape\"");
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [1]})"), "missing field \"data_offsets\"");
  expect_rejected(one_tensor(R"([1, 2])"), "entry is not a JSON object");
  expect_rejected(one_tensor(R"({"dtype": 64, "shape": [1], "data_offsets": [0, 8]})"), "\"dtype\" is not a string");
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": "1", "data_offsets": [0, 8]})"), "\"shape\" is not an array");
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [1.0], "data_offsets": [0, 8]})"), "must be integers");
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [1], "data_offsets": [0]})"), "\"data_offsets\" must be");
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [1], "data_offsets": [0, 8.0]})"), "\"data_offsets\" must be");
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [1], "data_offsets": [-8, 0]})"), "\"data_offsets\" must be");
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [1], "data_offsets": [0, 8], "extra": 1})"),
                  "unexpected field \"extra\"");
  // The tensor is named in the message.
  expect_rejected(one_tensor(R"({"shape": [1], "data_offsets": [0, 8]})"), "tensor \"x\"");
}

TEST(SafetensorsCorrupt, RejectsUnknownDtype) {
  expect_rejected(one_tensor(R"({"dtype": "F16", "shape": [4], "data_offsets": [0, 8]})"), "unknown dtype \"F16\"");
  expect_rejected(one_tensor(R"({"dtype": "f64", "shape": [1], "data_offsets": [0, 8]})"), "unknown dtype \"f64\"");
}

TEST(SafetensorsCorrupt, RejectsNegativeAndOverflowingDimensions) {
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [-1, -8], "data_offsets": [0, 8]})"), "negative dimension");
  expect_rejected(one_tensor(R"({"dtype": "U8", "shape": [4611686018427387904, 4], "data_offsets": [0, 8]})"),
                  "too many elements");
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [4611686018427387904], "data_offsets": [0, 8]})"),
                  "too large");
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [18446744073709551615], "data_offsets": [0, 8]})"),
                  "must be integers");
}

TEST(SafetensorsCorrupt, RejectsBadDataOffsets) {
  // Past the end of the data buffer (also by a huge amount).
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [2], "data_offsets": [0, 16]})", 8), "exceed the data buffer");
  expect_rejected(one_tensor(R"({"dtype": "U8", "shape": [1], "data_offsets": [18446744073709551614, 18446744073709551615]})"),
                  "exceed the data buffer");
  // end < begin.
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [0], "data_offsets": [8, 0]})"), "end < begin");
  // Byte count different from numel * dtype_size.
  expect_rejected(one_tensor(R"({"dtype": "F64", "shape": [2], "data_offsets": [0, 8]})", 16), "needs 16");
  expect_rejected(one_tensor(R"({"dtype": "F32", "shape": [1], "data_offsets": [0, 8]})", 8), "needs 4");
}

TEST(SafetensorsCorrupt, RejectsOverlappingRanges) {
  expect_rejected(make_buffer(R"({"a": {"dtype": "F64", "shape": [1], "data_offsets": [0, 8]},)"
                              R"( "b": {"dtype": "F64", "shape": [1], "data_offsets": [4, 12]}})",
                              zeros(16)),
                  "tensors \"a\" and \"b\" have overlapping data ranges");
  // Identical ranges, and one range nested inside a longer earlier one.
  expect_rejected(make_buffer(R"({"a": {"dtype": "U8", "shape": [4], "data_offsets": [0, 4]},)"
                              R"( "b": {"dtype": "U8", "shape": [4], "data_offsets": [0, 4]}})",
                              zeros(4)),
                  "overlapping");
  expect_rejected(make_buffer(R"({"a": {"dtype": "U8", "shape": [8], "data_offsets": [0, 8]},)"
                              R"( "b": {"dtype": "U8", "shape": [1], "data_offsets": [5, 6]},)"
                              R"( "c": {"dtype": "U8", "shape": [1], "data_offsets": [6, 7]}})",
                              zeros(8)),
                  "overlapping");
}

TEST(SafetensorsCorrupt, RejectsNonStringMetadata) {
  expect_rejected(make_buffer(R"({"__metadata__": {"config": {"latent_dim": 3}}})"),
                  "\"__metadata__\" value of \"config\" is not a string");
  expect_rejected(make_buffer(R"({"__metadata__": {"n": 1}})"), "is not a string");
  expect_rejected(make_buffer(R"({"__metadata__": ["a"]})"), "\"__metadata__\" is not a JSON object");
}

TEST(SafetensorsCorrupt, RejectsBoolBytesOtherThanZeroOrOne) {
  std::vector<std::byte> data{std::byte{1}, std::byte{2}};
  expect_rejected(make_buffer(R"({"m": {"dtype": "BOOL", "shape": [2], "data_offsets": [0, 2]}})", data),
                  "neither 0 nor 1");
}

// Every truncation of a valid file is either rejected cleanly or (never) read out of bounds;
// under ASan this also proves no prefix is read past its end.
TEST(SafetensorsCorrupt, EveryTruncationIsRejected) {
  const std::vector<std::byte> full = serialize(sample_file());
  for (size_t n = 0; n < full.size(); ++n) {
    const std::vector<std::byte> prefix(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_THROW(parse(prefix, "prefix"), InputError) << "prefix of " << n << " bytes";
  }
}

// ---------------------------------------------------------------- reading a file in place

// Writes `bytes` to `path` as they are (no validation).
void write_raw(const fs::path& path, const std::vector<std::byte>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// read() parses the file's mapping: the same tensors and metadata as parse() of the same bytes.
TEST_F(SafetensorsFiles, ReadOfTheMappedFileMatchesParse) {
  const fs::path path = dir_ / "sample.safetensors";
  const std::vector<std::byte> bytes = serialize(sample_file());
  write_raw(path, bytes);
  const File copied = parse(bytes, "copied");
  const File mapped = read(path.string());
  ASSERT_EQ(mapped.tensors.size(), copied.tensors.size());
  EXPECT_EQ(mapped.metadata, copied.metadata);
  EXPECT_EQ(mapped.source, path.string());
  for (const auto& [name, t] : mapped.tensors) EXPECT_TRUE(same_bits(t, copied.at(name))) << name;
}

// A file shorter than its header says is an InputError naming it, read from disk as from memory.
TEST_F(SafetensorsFiles, EveryTruncatedFileIsRejectedByRead) {
  const std::vector<std::byte> full = serialize(sample_file());
  const fs::path path = dir_ / "prefix.safetensors";
  for (size_t n = 0; n < full.size(); ++n) {
    write_raw(path, std::vector<std::byte>(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n)));
    try {
      read(path.string());
      ADD_FAILURE() << "read a prefix of " << n << " bytes";
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr(path.string())) << n;
    }
  }
}

// What cannot be mapped (a FIFO) is read to its end, with the same result.
TEST_F(SafetensorsFiles, ReadsAFileThatCannotBeMapped) {
  const fs::path fifo = dir_ / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::vector<std::byte> bytes = serialize(sample_file());
  std::thread writer([&] { write_raw(fifo, bytes); });
  const File f = read(fifo.string());
  writer.join();
  const File copied = parse(bytes, "copied");
  ASSERT_EQ(f.tensors.size(), copied.tensors.size());
  for (const auto& [name, t] : f.tensors) EXPECT_TRUE(same_bits(t, copied.at(name))) << name;
}

// ---------------------------------------------------------------- atomic writes

TEST_F(SafetensorsFiles, WriteAtomicWritesCompleteFileAndLeavesNoTemporary) {
  const std::string path = (dir_ / "out.safetensors").string();
  write_atomic(path, sample_file());
  const File g = read(path);
  EXPECT_TRUE(same_bits(g.at("b.f64"), sample_file().at("b.f64")));
  EXPECT_FALSE(fs::exists(temporary_path_for(path)));
  EXPECT_EQ(temporary_path_for(path), path + ".tmp." + std::to_string(::getpid()));

  // Overwriting replaces the old content.
  File small;
  small.tensors["only"] = Tensor::from_doubles(DType::F64, {1}, {3.0});
  write_atomic(path, small);
  EXPECT_EQ(read(path).tensors.size(), 1u);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(SafetensorsFiles, WriteAtomicIntoMissingDirectoryLeavesNoFile) {
  const fs::path missing = dir_ / "no_such_dir";
  const std::string path = (missing / "out.safetensors").string();
  try {
    write_atomic(path, sample_file());
    ADD_FAILURE() << "wrote into a missing directory";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), HasSubstr(path));
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(temporary_path_for(path)));
  EXPECT_FALSE(fs::exists(missing));
  EXPECT_TRUE(fs::is_empty(dir_));
}

TEST_F(SafetensorsFiles, WriteAtomicFailureKeepsTheOldFile) {
  const std::string path = (dir_ / "out.safetensors").string();
  write_atomic(path, sample_file());
  const auto before = fs::file_size(path);
  File bad;
  bad.tensors["bad"] = Tensor{DType::F64, {3}, zeros(8)};
  EXPECT_THROW(write_atomic(path, bad), InputError);
  EXPECT_EQ(fs::file_size(path), before);
  EXPECT_FALSE(fs::exists(temporary_path_for(path)));

  // Rename onto a directory fails after the temporary was written: it is removed again.
  const fs::path dir_target = dir_ / "a_directory";
  fs::create_directories(dir_target / "child");
  EXPECT_THROW(write_atomic(dir_target.string(), sample_file()), InputError);
  EXPECT_FALSE(fs::exists(temporary_path_for(dir_target.string())));
  EXPECT_TRUE(fs::is_directory(dir_target / "child"));
}

TEST_F(SafetensorsFiles, WriteFileAtomicText) {
  const std::string path = (dir_ / "note.txt").string();
  write_file_atomic(path, std::string_view("hello\n"));
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "hello");
}

// The file write_atomic writes is serialize()'s bytes.
TEST_F(SafetensorsFiles, WriteAtomicWritesTheSerializedBytes) {
  const fs::path path = dir_ / "sample.safetensors";
  write_atomic(path.string(), sample_file());
  std::ifstream in(path, std::ios::binary);
  const std::string got((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::vector<std::byte> want = serialize(sample_file());
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(std::memcmp(got.data(), want.data(), want.size()), 0);
}

}  // namespace
}  // namespace cwm::io
