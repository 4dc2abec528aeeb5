#pragma once
// Lookup tables shared by every case of a process that has the same pump: the geometry rows of
// one (geometry, table options) pair (engine/geometry_tables.hpp), each beta row built once and
// used by every locked case whose beta falls next to it and by every free-stator case, and the
// generated area files of one (port plate, geometry, table options). Keys are the exact bits of
// everything a table is computed from, so a hit is bit-identical to building the table for the
// case; thread-safe (a key asked for by several threads at once is built once).
//
// Memory is bounded: geometry rows are at most max_bytes in the cache (built blocks counted; least
// recently used row sets are dropped when an acquisition finds more; a dropped set lives on while a
// running case holds it) and at most kMaxAreaTables area tables are kept. One full table of the
// reference pump (7 DCs, 0.5 deg, 100 beta intervals) is 77 MB; an area table 0.24 MB.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "engine/area_table.hpp"
#include "engine/case.hpp"
#include "engine/geometry_tables.hpp"

namespace vdvp::engine {

struct TableCacheStats {
  int64_t row_sets = 0;      // GeometryRows created: distinct (geometry, table options)
  int64_t rows_built = 0;    // beta rows with some block computed (also in sets dropped since)
  int64_t blocks_built = 0;  // blocks computed in those rows (GeometryRows::kBlock phi cells)
  double rows_build_s = 0;   // time spent computing those blocks
  int64_t area_builds = 0;   // area tables generated
  int64_t geometry_requests = 0;
  int64_t area_requests = 0;
  int64_t evicted_row_sets = 0;
  int64_t blends_built = 0;  // locked-stator rows blended at one beta (cached per beta)
  size_t bytes = 0;          // geometry rows held by the cache now
};

class TableCache {
 public:
  static constexpr size_t kDefaultMaxBytes = size_t{1} << 30;  // 1 GiB: 13 full reference tables
  static constexpr size_t kMaxAreaTables = 64;
  // A locked case's blended row at its beta (0.77 MB for the reference pump), kept for the
  // cases of a DOE that share a displacement level.
  static constexpr size_t kMaxBlends = 16;

  explicit TableCache(size_t max_bytes = kDefaultMaxBytes);
  TableCache(const TableCache&) = delete;
  TableCache& operator=(const TableCache&) = delete;

  // The one cache of this process, shared by every study, evaluator and thread in it.
  static TableCache& process();

  // The rows of a geometry with these options (created empty; rows are built on first use).
  std::shared_ptr<const GeometryRows> rows(const PumpGeometry& g, const TableOptions& o);
  // What build_geometry_tables(c) builds, on shared rows: for a locked stator the blended row at
  // its beta (only the two rows around it are built; one blend per beta, shared), otherwise the
  // whole stroke (rows built as the stator reaches them; one table object shared by every free case
  // of the pump).
  std::shared_ptr<const GeometryTables> geometry(const Case& c);
  // What build_area_table(p, o) builds, generated once per key; a pump with an area file (CSV)
  // returns that file.
  std::shared_ptr<const AreaTable> areas(const Pump& p, const TableOptions& o);

  TableCacheStats stats() const;
  void clear();

 private:
  struct RowEntry {
    std::shared_ptr<const GeometryRows> rows;
    std::shared_ptr<const GeometryTables> full;  // the whole-stroke view, made on first use
    uint64_t last_use = 0;
  };
  // A table built once per key, outside the lock, by whoever asks first.
  template <class T>
  struct Slot {
    std::once_flag once;
    std::shared_ptr<const T> table;
  };
  template <class T>
  struct SlotEntry {
    std::shared_ptr<Slot<T>> slot;
    uint64_t last_use = 0;
  };
  template <class T>
  using SlotMap = std::map<std::string, SlotEntry<T>>;
  // The slot of key in m, created (dropping the least recently used one beyond max) if new.
  template <class T>
  std::shared_ptr<Slot<T>> slot(SlotMap<T>& m, std::string key, size_t max);  // mu_ held
  RowEntry& row_entry(const PumpGeometry& g, const TableOptions& o);          // mu_ held
  void evict_rows(const std::string& keep);                                   // mu_ held

  size_t max_bytes_;
  mutable std::mutex mu_;
  std::map<std::string, RowEntry> rows_;
  SlotMap<AreaTable> areas_;
  SlotMap<GeometryTables> blends_;
  uint64_t tick_ = 0;
  TableCacheStats counts_;  // row_sets, requests, evictions
  std::atomic<int64_t> area_builds_{0};
  std::atomic<int64_t> blend_builds_{0};
  int64_t evicted_rows_built_ = 0;
  int64_t evicted_blocks_built_ = 0;
  double evicted_build_s_ = 0;
};

// Cache keys: the exact bits of every input of the table (exposed for tests).
std::string geometry_key(const PumpGeometry& g, const TableOptions& o);
std::string area_key(const Pump& p, const TableOptions& o);

}  // namespace vdvp::engine
