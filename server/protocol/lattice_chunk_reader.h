// The opening every lattice decoder (lattice_polygon_code.h, lattice_point_code.h) shares: the
// chunk's parameters checked, a range decoder over its code, and the cells of its block that
// it names. Errors are DataLoss prefixed with the code's name ("lattice point chunk: ...").
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/status.h"
#include "protocol/lattice_cells.h"
#include "protocol/range_coder.h"

namespace flatland::protocol {

class LatticeChunkReader {
 public:
  LatticeChunkReader(std::string name, std::string_view code)
      : name_(std::move(name)), decoder_(code) {}
  LatticeChunkReader(const LatticeChunkReader&) = delete;
  LatticeChunkReader& operator=(const LatticeChunkReader&) = delete;

  // checkLatticeChunk for this code.
  Status check(double step_m, uint32_t cell_steps, uint32_t max_cell_steps, int block_cells) const {
    return checkLatticeChunk(name_, step_m, cell_steps, max_cell_steps, block_cells);
  }
  // One 0/1 per cell of the block of block_cells^3 cells, in cell-mask order.
  std::vector<int> namedCells(NamedCellModels& models, int block_cells) {
    std::vector<int> named(static_cast<size_t>(block_cells * block_cells * block_cells), 0);
    codeNamedCells(io_, models, block_cells, named);
    return named;
  }
  RangeReader& io() { return io_; }
  bool overrun() const { return decoder_.overrun(); }
  Status corrupt(const std::string& what) const { return dataLoss(name_ + ": " + what); }

 private:
  std::string name_;
  RangeDecoder decoder_;
  RangeReader io_{decoder_};
};

}  // namespace flatland::protocol
