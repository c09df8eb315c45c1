#include "canopy/sim/map_loader.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "yaml_util.h"

namespace canopy::sim {

namespace {

using Reader = detail::YamlReader<MapError>;

[[noreturn]] void pgmFail(const std::string& path, std::string_view problem) {
  throw MapError(fmt::format("{}: {}", path, problem));
}

/// Reads one header token of a PGM, skipping whitespace and '#' comments.
std::string headerToken(std::istream& in, const std::string& path) {
  std::string token;
  int c = in.get();
  while (c != EOF) {
    if (c == '#') {
      while (c != EOF && c != '\n') c = in.get();
    } else if (std::isspace(c)) {
      if (!token.empty()) return token;
    } else {
      token.push_back(static_cast<char>(c));
    }
    c = in.get();
  }
  if (token.empty()) pgmFail(path, "truncated header");
  return token;
}

int headerNumber(std::istream& in, const std::string& path, std::string_view what) {
  const std::string token = headerToken(in, path);
  int value = 0;
  std::size_t used = 0;
  try {
    value = std::stoi(token, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != token.size() || value <= 0) {
    pgmFail(path, fmt::format("bad {} '{}' in the header", what, token));
  }
  return value;
}

}  // namespace

MapMetadata readMapMetadata(const std::string& yaml_path) {
  const Reader r(yaml_path);
  const YAML::Node root = r.loadFile();
  if (!root.IsMap()) r.fail("", "not a map_server YAML file (expected a mapping)");
  r.onlyKeys(root, "",
             {"image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode"});
  for (const char* key : {"image", "resolution", "origin", "occupied_thresh", "free_thresh"}) {
    if (!root[key]) r.fail(key, "missing");
  }
  MapMetadata meta;
  const std::string image = r.text(root["image"], "image");
  if (image.empty()) r.fail("image", "empty");
  const std::filesystem::path image_path(image);
  meta.image = image_path.is_absolute()
                   ? image
                   : (std::filesystem::path(yaml_path).parent_path() / image_path).string();
  meta.resolution = r.number(root["resolution"], "resolution");
  if (!(meta.resolution > 0.0) || !std::isfinite(meta.resolution)) {
    r.fail("resolution", "must be a positive number");
  }
  const Eigen::VectorXd origin = r.numbers(root["origin"], "origin", 3);
  if (!origin.allFinite()) r.fail("origin", "must be finite");
  if (origin[2] != 0.0) r.fail("origin", "a rotated map (nonzero yaw) is not supported");
  meta.origin = origin.head<2>();
  if (root["negate"]) meta.negate = r.boolean(root["negate"], "negate");
  meta.occupied_thresh = r.number(root["occupied_thresh"], "occupied_thresh");
  meta.free_thresh = r.number(root["free_thresh"], "free_thresh");
  for (const auto& [key, value] : {std::pair{"occupied_thresh", meta.occupied_thresh},
                                   std::pair{"free_thresh", meta.free_thresh}}) {
    if (!(value >= 0.0 && value <= 1.0)) r.fail(key, "must be between 0 and 1");
  }
  if (!(meta.free_thresh < meta.occupied_thresh)) {
    r.fail("free_thresh", "must be below occupied_thresh");
  }
  if (root["mode"]) {
    const std::string mode = r.text(root["mode"], "mode");
    if (mode == "trinary") {
      meta.mode = MapMode::Trinary;
    } else if (mode == "scale") {
      meta.mode = MapMode::Scale;
    } else {
      r.fail("mode", fmt::format("'{}' is not supported (trinary or scale)", mode));
    }
  }
  return meta;
}

GreyImage readPgm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) pgmFail(path, "cannot read the file");
  char magic[2] = {0, 0};
  in.read(magic, 2);
  if (in.gcount() != 2 || magic[0] != 'P' || (magic[1] != '5' && magic[1] != '2')) {
    const std::string seen(magic,
                           static_cast<std::size_t>(std::max<std::streamsize>(0, in.gcount())));
    pgmFail(path, fmt::format("not a PGM file (magic '{}'; only P5 and P2 are read)", seen));
  }
  const bool binary = magic[1] == '5';
  GreyImage image;
  image.width = headerNumber(in, path, "width");
  image.height = headerNumber(in, path, "height");
  const int maxval = headerNumber(in, path, "maxval");
  if (maxval > 255) pgmFail(path, fmt::format("16-bit PGM (maxval {}) is not supported", maxval));
  const auto count = static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height);
  if (count > (std::size_t{1} << 28)) pgmFail(path, "image too large");
  image.pixels.resize(count);
  std::size_t read = 0;
  if (binary) {
    in.read(reinterpret_cast<char*>(image.pixels.data()), static_cast<std::streamsize>(count));
    read = static_cast<std::size_t>(in.gcount());
  } else {
    for (; read < count; ++read) {
      int v = 0;
      if (!(in >> v)) {
        if (!in.eof()) pgmFail(path, fmt::format("bad pixel value at pixel {}", read));
        break;
      }
      if (v < 0 || v > maxval) {
        pgmFail(path, fmt::format("pixel {} is {}, above maxval {}", read, v, maxval));
      }
      image.pixels[read] = static_cast<std::uint8_t>(v);
    }
  }
  if (read != count) pgmFail(path, fmt::format("truncated: {} of {} pixels", read, count));
  if (maxval != 255) {
    for (auto& p : image.pixels) {
      if (p > maxval) pgmFail(path, fmt::format("pixel value {} above maxval {}", p, maxval));
      p = static_cast<std::uint8_t>(std::lround(p * 255.0 / maxval));
    }
  }
  return image;
}

OccupancyGrid gridFromImage(const GreyImage& image, const MapMetadata& meta) {
  OccupancyGrid grid(image.width, image.height, meta.resolution, meta.origin, kUnknown);
  for (int row = 0; row < image.height; ++row) {
    for (int col = 0; col < image.width; ++col) {
      const double v = image.pixels[static_cast<std::size_t>(row) * image.width + col];
      const double p = meta.negate ? v / 255.0 : (255.0 - v) / 255.0;
      std::int8_t value = kUnknown;
      if (p > meta.occupied_thresh) {
        value = kOccupied;
      } else if (p < meta.free_thresh) {
        value = kFree;
      } else if (meta.mode == MapMode::Scale) {
        const double scaled = (p - meta.free_thresh) / (meta.occupied_thresh - meta.free_thresh);
        value = static_cast<std::int8_t>(1 + std::lround(98.0 * scaled));
      }
      grid.setValue({col, image.height - 1 - row}, value);
    }
  }
  return grid;
}

OccupancyGrid loadMap(const std::string& yaml_path) {
  const MapMetadata meta = readMapMetadata(yaml_path);
  return gridFromImage(readPgm(meta.image), meta);
}

}  // namespace canopy::sim
