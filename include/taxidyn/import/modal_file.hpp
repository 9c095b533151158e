#pragma once
// The neutral modal-model format (docs/modal-format.md): a TOML header and four CSV
// tables beside it — modes, grids (with their lumped masses), shapes at grids, and the
// recovery maps of saved channels. `taxidyn modes CONFIG --save FILE` writes any model
// in it (beam, stick, imported); `[structure] type = "modal"` runs from it, byte for
// byte as the original when the config asks for the same gears. Shapes are read as a
// stream and reduced on the fly to the rows the run needs.
#include <Eigen/Dense>
#include <string>
#include <vector>

#include "taxidyn/structure/grid_model.hpp"
#include "taxidyn/structure/modal_model.hpp"

namespace taxidyn::import {

// The header and the grids (small): what a config resolves its references against.
struct ModalFile {
  std::string path;                 // the TOML header
  std::string source;               // what the model was made from
  double gravity = 0, weight = 0;
  int modes = 0;
  std::vector<std::string> gears;   // grids of the gears the saved channels' gear terms belong to
  std::string modes_csv, grids_csv, shapes_csv, channels_csv;  // text form
  // The binary twin: FILE.f64 (float64 blocks) and FILE.f64.json (this header).
  bool binary = false;
  std::string data;                 // the .f64 file
  struct Block {
    std::string name;
    long offset = 0, rows = 0, cols = 0;  // offset in doubles
  };
  std::vector<Block> blocks;        // modes, grids, shapes, map_q, map_v, map_a, map_f, map_c
  std::vector<std::string> kind_names, shape_grids, channel_names, channel_units;
  bool slopes = true;               // shapes has w, a, b rows per grid (else w only)
  structure::GridModel grids;       // names, positions, lumped masses; symmetric
};
ModalFile readModalHeader(const std::string& path);

// The run's model from a neutral file: the saved channels (all of them, first), then
// the request's cuts and points from the grids. `gear_grids`: the config's gears, which
// must be the saved ones when a saved channel has gear terms.
structure::ModalModel readModalModel(const ModalFile& f, const structure::ModelRequest& req);

// What a save writes: the model, its grids and the shapes it has at some of them.
struct ModalSave {
  const structure::ModalModel* model = nullptr;
  const structure::GridModel* grids = nullptr;
  std::vector<int> shape_grids;     // grids with shapes, ascending
  Eigen::MatrixXd shapes;           // 3·shape_grids × modes: w, a, b of each (w only: shape_grids × modes)
  bool slopes = true;               // shapes has a and b rows
  std::vector<std::string> gears;   // grid names of the model's gears (its map_f columns)
  std::string source;
};
// Writes FILE (the TOML header) and FILE's stem + .modes.csv, .grids.csv, .shapes.csv,
// .channels.csv beside it, each completely or not at all (temporary, then renamed); a
// FILE ending in .f64 is the binary twin: FILE (float64 blocks) and FILE.json.
void writeModalFile(const std::string& path, const ModalSave& s);

}  // namespace taxidyn::import
