// Compressed rows (row starts + items) by a stable counting sort, the one
// mechanism behind the cell bins, the contact lists' rows, the walls by cell
// and the engine's cross-block index.
#pragma once

#include <cstdint>
#include <vector>

namespace wetsilo {

/// gen(put) must give the same (row, item) pairs in the same order each time
/// it is called; it is called twice: put counts on the first pass and places
/// on the second. start gets rows + 1 entries; a row keeps gen's order.
template <class Item, class Gen>
void fill_rows(std::size_t rows, std::vector<std::uint32_t>& start, std::vector<Item>& items, Gen&& gen) {
  start.assign(rows + 1, 0);
  gen([&](std::size_t row, const Item&) { ++start[row + 1]; });
  for (std::size_t r = 0; r < rows; ++r) start[r + 1] += start[r];
  items.resize(start[rows]);
  std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
  gen([&](std::size_t row, const Item& item) { items[fill[row]++] = item; });
}

}  // namespace wetsilo
