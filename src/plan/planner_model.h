#pragma once
// The planner's files (docs/formats.md, "Planner model" and "Planner checkpoint"): a small
// container of a JSON header and named float32 arrays, closed by a checksum.
//
//   8 bytes   magic: "AOSPLNR1" (model) or "AOSPCKP1" (checkpoint)
//   u64       header length n, then n bytes of JSON; header["arrays"] lists the arrays as
//             [{"name", "count"}] in file order
//   per array count float32 values
//   u64       FNV-1a 64 of every byte before it
// Integers and floats are little-endian. Written atomically (temp + rename).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "src/plan/planner_network.h"
#include "src/plan/target_images.h"

namespace aos::plan {

/// The newest planner model format: 2 adds network.image_channels (the CNN encoder).
/// Version 1 files are read; a model is written in the oldest format that holds it.
inline constexpr int kPlannerModelFormat = 2;

struct FloatArrayFile {
  nlohmann::json header;  ///< Without "arrays" (added on write, removed on read).
  std::vector<std::pair<std::string, std::vector<float>>> arrays;

  const std::vector<float>& array(const std::string& name, const std::string& source) const;
};

/// What a file of this magic holds ("planner model", "planner checkpoint", ...), empty
/// when the magic is not one of AOS's.
std::string_view float_array_file_kind(std::string_view magic);

/// Bytes packed three to a float (b0 + 256 b1 + 65536 b2, exact: float32 holds every
/// integer below 2^24), so that a container's array can carry a byte blob (images, a
/// trainer's serialised state).
std::vector<float> pack_bytes(std::string_view bytes);
inline std::vector<float> pack_bytes(const std::vector<std::uint8_t>& bytes) {
  return pack_bytes(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}
/// The `count` bytes of such a packing. @throws InputError "SOURCE: array 'NAME': problem"
/// when `packed` is not one.
std::vector<std::uint8_t> unpack_bytes(const std::vector<float>& packed, size_t count, const std::string& source,
                                       const std::string& name);

/// @throws InputError naming the path when it cannot be written.
void write_float_array_file(const std::filesystem::path& path, const std::string& magic, const FloatArrayFile& f);

/// One array of a float-array file as it is written: its name, its length, and a function
/// that hands its values to `put` in pieces, so that a checkpoint's arrays (a replay buffer,
/// the optimiser's moments) are streamed to the file, never copied whole.
struct FloatArraySource {
  using Put = std::function<void(std::span<const float>)>;
  std::string name;
  std::size_t count = 0;
  std::function<void(const Put& put)> values;
};
/// An array that is already in memory, by reference: it must outlive the write.
FloatArraySource float_array_view(std::string name, std::span<const float> values);
/// The same bytes as the FloatArrayFile overload, streamed. A source that puts other than
/// `count` values is a bug (aborts). @throws InputError naming the path.
void write_float_array_file(const std::filesystem::path& path, const std::string& magic, const nlohmann::json& header,
                            const std::vector<FloatArraySource>& arrays);
/// @throws InputError "PATH: problem" for a missing file, a wrong magic, a truncated or
/// corrupted file (checksum), or a malformed header.
FloatArrayFile read_float_array_file(const std::filesystem::path& path, const std::string& magic);
/// The same on a file's bytes; `source` names it in messages.
FloatArrayFile parse_float_array_file(std::string_view bytes, const std::string& source, const std::string& magic);

/// Reads the fields of a model file's header, each error "SOURCE: field 'x': problem"
/// (the baselines' model files, docs/formats.md).
class HeaderFields {
 public:
  HeaderFields(const nlohmann::json& header, std::string source) : h_(header), source_(std::move(source)) {}
  [[noreturn]] void fail(const std::string& field, const std::string& problem) const;
  long long integer(const std::string& field, long long lo, long long hi) const;
  double number(const std::string& field, double lo, double hi) const;
  std::string text(const std::string& field) const;

 private:
  const nlohmann::json& h_;
  std::string source_;
};

/// The array "parameters" of `f`: exactly `count` finite values, else "SOURCE: array
/// 'parameters': problem".
std::vector<float> checked_parameters(const FloatArrayFile& f, const std::string& source, int count);

/// A trained planner: its shape, provenance and parameters.
struct PlannerModel {
  NetworkShape shape;
  int encoder_version = 0;
  bool stop_action = false;
  std::string config_hash;          ///< Of the training config (PlannerConfig::canonical).
  std::string detector_model_hash;  ///< Of the detector model file's bytes it trained with.
  std::string stage;                ///< "init", "bc", "dagger", "a2c".
  std::int64_t env_steps = 0;       ///< A2C environment steps.
  std::int64_t updates = 0;         ///< A2C updates.
  std::int64_t pretrain_steps = 0;  ///< Imitation gradient steps.
  /// With shape.target_images (TD-RL): what each of the `targets` word-table columns is.
  std::vector<TargetImage> target_images;
  std::vector<float> parameters;

  nlohmann::json header() const;
  /// @throws InputError "SOURCE: field 'x': problem".
  static PlannerModel from_header(const nlohmann::json& header, const std::string& source);
};

/// Reads the model of a container whose header is a model header (a model file) or holds
/// one under "model" (a checkpoint), with its "parameters" array, checked against the
/// shape. @throws InputError "PATH: problem".
PlannerModel planner_model_from(const FloatArrayFile& f, const nlohmann::json& header, const std::string& source);

void save_planner_model(const std::filesystem::path& path, const PlannerModel& model);
/// Checks the format version, the encoder version and that the parameter count matches
/// the shape. @throws InputError "PATH: problem".
PlannerModel load_planner_model(const std::filesystem::path& path);
PlannerModel parse_planner_model(std::string_view bytes, const std::string& source);

/// FNV-1a 64 of a file's bytes, as 16 hex digits. @throws InputError if unreadable.
std::string file_hash(const std::filesystem::path& path);

}  // namespace aos::plan
