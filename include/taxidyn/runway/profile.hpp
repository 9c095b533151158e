#pragma once
// Runway elevation profiles (docs/model.md §5.1): the AM-2 mat plus user features, combined by
// summation. Height and slope queries; breakpoints (kinks, steps, curvature jumps)
// are listed so that integrators can land on them.
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace taxidyn::runway {

// AM-2 repair mat: linear ramp up, flat top, linear ramp down.
struct Am2MatParams {
  double start = 1272.0;  // runway position where the fore ramp begins [length]
  double length = 936.0;  // total length including both ramps [length]
  double ramp = 48.0;     // length of each ramp [length]
  double height = 1.5;    // height of the flat top [length]
};

// Linear ramp from 0 to `height` over `length`, then held; length 0 is a step.
struct RampParams {
  double start = 0.0;   // runway position where the ramp begins [length]
  double length = 0.0;  // ramp length, 0 for a step [length]
  double height = 0.0;  // rise, negative for a drop [length]
};

// 1−cos bump: r = height/2·(1 − cos(2π(X−start)/length)) on [start, start+length].
struct CosineBumpParams {
  double start = 0.0;   // [length]
  double length = 0.0;  // [length], > 0
  double height = 0.0;  // peak height, negative for a dip [length]
};

// How a profile file lays out its samples (docs/runway-measured.md).
enum class ProfileFormat {
  Csv,      // comma-separated rows, an optional header line (the default, docs/model.md §5.1)
  Columns,  // plain text of profilers: columns separated by blanks or commas, header lines
};

struct ProfileLayout {
  ProfileFormat format = ProfileFormat::Csv;
  int header_lines = -1;     // lines skipped at the top; −1: automatic
  int distance_column = 0;   // 1-based; 0: the default (1; csv without columns: exactly 2 fields)
  int elevation_column = 0;  // 1-based; 0: the default (2)
};

// Tabulated profile: points (distance, elevation) from a file, held at the end values
// outside the table. By default linear between the points, every point a kink; with
// `smooth`, a C² cubic through the points (cubic Hermite with the slopes of the
// interpolating spline, computed locally) whose only kinks are the ends and `kinks`.
// A table is either in memory (x, r) or streamed from `file` (`streamed`: the config's
// tables; scanProfile validated the file and learned its extent), read through a
// bounded window at run time whatever its length.
struct TabulatedParams {
  std::string file;            // profile path (as written in the config, resolved)
  std::vector<double> x;       // strictly increasing [length] (in memory only)
  std::vector<double> r;       // elevation [length] (in memory only)
  double scale = 1.0;          // multiplies the elevations [-]
  double offset = 0.0;         // shifts the distances [length]
  // Reading the file (streamed tables, readProfile).
  ProfileLayout layout;
  double distance_factor = 1.0;  // file distance unit → config length unit
  double height_factor = 1.0;    // file elevation unit → config length unit
  // Processing: high-pass cutoff wavelength [length] (0: none); the smooth interpolant
  // and its kinks, distances as in the file's distance column (before unit and offset).
  double highpass = 0.0;
  bool smooth = false;
  std::vector<double> kinks;
  // Streamed: the file is read at run time; rows and extent (offset and units applied)
  // and the row indices of the kinks, learned by scanProfile.
  bool streamed = false;
  long rows = 0;
  double first = 0.0;  // runway position of the first point [length]
  double last = 0.0;   // runway position of the last point [length]
  std::vector<long> kink_rows;
};

// Random profile of an ISO 8608 roughness class: one realization, fixed by `seed`, of
// the displacement PSD G_d(n) = level·(n/n0)^−waviness, n0 = 0.1 cycles/m, on the band
// [n_min, n_max], raised-cosine tapered in and out so that it starts and ends at 0 with
// zero slope. Generated on the fly (docs/runway-iso8608.md): memory does not grow with
// `length`. The standard's quantities stay in SI; `metre` converts them.
struct Iso8608Params {
  double level = 256e-6;        // G_d(n0) [m³]; 256e-6 is class C's geometric mean
  double waviness = 2.0;        // w [-]
  std::uint64_t seed = 0;       // the realization
  double start = 0.0;           // runway position where it begins [length]
  double length = 0.0;          // how far it extends, > 0 [length]
  std::optional<double> taper;  // length of each ramp in and out [length]; absent: one
                                // longest wavelength, 1/n_min; 0: a step in and out
  double n_min = 0.011;         // lowest spatial frequency [cycles/m]
  double n_max = 2.83;          // highest spatial frequency [cycles/m]
  int components = 2000;        // harmonics, one per log-spaced sub-band of the band
  double metre = 1.0;           // the config's length units in one metre
};

using FeatureParams = std::variant<Am2MatParams, RampParams, CosineBumpParams, TabulatedParams, Iso8608Params>;

struct NamedFeature {
  std::string name;  // config table name
  FeatureParams params;
  // Lateral band of the tracks that see the feature (closed; ±inf: open) [length].
  double y_min = -std::numeric_limits<double>::infinity();
  double y_max = std::numeric_limits<double>::infinity();
  bool seenAt(double y) const { return y_min <= y && y <= y_max; }
};

// Height and slope of the profile at a position.
struct ProfileSample {
  double height;  // elevation r [length]
  double slope;   // dr/dX [-]
};

// One feature of the profile: a profile source (a virtual edge of the engine).
class Feature {
 public:
  virtual ~Feature() = default;
  // Height and slope of the piece that contains `x_piece` (the piece [a, b) with
  // a ≤ x_piece < b), its formula evaluated at `x`. With x_piece = x this is the
  // ordinary query with the right-hand slope at a kink.
  virtual ProfileSample evalOnPiece(double x, double x_piece) const = 0;
  // The smallest breakpoint strictly greater than x, +inf if none.
  virtual double nextBreak(double x) const = 0;
  // Whether one instance may serve every gear's track, their queries interleaved (the
  // gears' tracks then build it once: an ISO 8608 road's blocks are computed once for
  // all the gears that run on it). Not a feature whose cache is a window that follows
  // one wheel along a file.
  virtual bool shareable() const { return true; }
};

// The last point of a tabulated feature: beyond it the wheel runs on held data.
struct TableEnd {
  std::string name;  // config table name (runway.<name>)
  double x;          // runway position of the last point, offset applied [length]
  double first;      // runway position of its first point [length]
};

// The runway: the sum of its features (flat, r = 0, where no feature is defined).
// A generated feature (ISO 8608) keeps a cache behind its const queries: a Profile, and
// its copies and the other tracks of tracks(), which share its features, are queried
// from one thread at a time.
class Profile {
 public:
  Profile() = default;
  explicit Profile(const std::vector<NamedFeature>& features);
  // The profile of the track at lateral position y: the features whose band holds y.
  Profile(const std::vector<NamedFeature>& features, double y);
  // The tracks at lateral positions ys (one per gear), each as Profile(features, y),
  // every shareable() feature built once for all the tracks that see it.
  static std::vector<Profile> tracks(const std::vector<NamedFeature>& features, const std::vector<double>& ys);

  ProfileSample eval(double x) const { return evalOnPiece(x, x); }
  ProfileSample evalOnPiece(double x, double x_piece) const;
  double height(double x) const { return eval(x).height; }
  double slope(double x) const { return eval(x).slope; }
  double nextBreak(double x) const;
  // The ends of its tabulated features, in config order.
  const std::vector<TableEnd>& tableEnds() const { return table_ends_; }
  // Tabulated feature i of tableEnds() alone at x (its held end values outside it).
  ProfileSample tableAt(std::size_t i, double x) const { return features_[table_features_[i]]->evalOnPiece(x, x); }
  // Its features, in config order (the ones it sees).
  const std::vector<std::shared_ptr<const Feature>>& features() const { return features_; }

 private:
  void add(const NamedFeature& f);
  void add(const NamedFeature& f, std::shared_ptr<const Feature> built);

  std::vector<std::shared_ptr<const Feature>> features_;
  std::vector<TableEnd> table_ends_;
  std::vector<std::size_t> table_features_;  // index in features_ of each table end
};

// Reads a tabulated profile from CSV into memory: two numeric columns (distance,
// elevation), an optional header line, '#' comments. Throws ConfigError naming the file
// and the line if a row is malformed or the distances are not strictly increasing.
TabulatedParams readProfileCsv(const std::string& path);

// Reads the whole profile that `t` describes (file, layout, units, scale, offset; not
// the high-pass) into memory: t with x and r filled (in config units, offset and scale
// applied, so that scale = 1 and offset = 0 after) and streamed = false.
TabulatedParams readProfile(TabulatedParams t);

// Scans the file of `t` once, in constant memory: validates every row (ConfigError
// naming the file and line), the points after units, scale and offset, the slopes and
// the kinks; fills rows, first, last, kink_rows and sets streamed. `name` is the
// config table's name (runway.<name>) for the messages.
void scanProfile(TabulatedParams& t, const std::string& name);

inline constexpr double kNoBreak = std::numeric_limits<double>::infinity();

}  // namespace taxidyn::runway
