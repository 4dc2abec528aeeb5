#include "engine/table_cache.hpp"

#include <cstring>
#include <vector>

#include "engine/simulate.hpp"

namespace vdvp::engine {
namespace {

// A field added to one of these structs must be added to its key (else two pumps that differ in
// it would share tables): the sizes below fail to compile until the key is updated.
static_assert(sizeof(PumpGeometry) == 11 * sizeof(double) + 2 * sizeof(std::vector<double>),
              "PumpGeometry changed: update geometry_key");
static_assert(sizeof(Kidney) == 5 * sizeof(double), "Kidney changed: update area_key");
static_assert(sizeof(ReliefGroove) == 5 * sizeof(double), "ReliefGroove changed: update area_key");
static_assert(sizeof(PortPlate) ==
                  2 * sizeof(Kidney) + sizeof(std::vector<ReliefGroove>) + sizeof(double),
              "PortPlate changed: update area_key");

void put(std::string& k, double v) {
  char b[sizeof v];
  std::memcpy(b, &v, sizeof v);
  k.append(b, sizeof v);
}
void put(std::string& k, const std::vector<double>& v) {
  put(k, static_cast<double>(v.size()));
  for (double x : v) put(k, x);
}
void put(std::string& k, const Kidney& kd) {
  for (double x : {kd.start_rad, kd.end_rad, kd.radial_width_m, kd.mean_radius_m, kd.max_area_m2})
    put(k, x);
}
void put_geometry(std::string& k, const PumpGeometry& g) {
  for (double x :
       {g.l, g.L, g.R, g.r, g.H, g.w, g.l_v, g.vane_mass, g.dead_volume, g.beta_min, g.beta_max})
    put(k, x);
  put(k, g.alpha);
  put(k, g.offset);
}
void put_options(std::string& k, const TableOptions& o) {
  put(k, o.dphi_deg);
  put(k, static_cast<double>(o.n_beta));
}

}  // namespace

std::string geometry_key(const PumpGeometry& g, const TableOptions& o) {
  std::string k = "geo:";
  put_geometry(k, g);
  put_options(k, o);
  return k;
}

std::string area_key(const Pump& p, const TableOptions& o) {
  // build_area_table reads the port plate, the geometry (frame, spans, stroke) and dphi only.
  std::string k = "area:";
  put(k, p.ports.suction);
  put(k, p.ports.delivery);
  put(k, static_cast<double>(p.ports.grooves.size()));
  for (const ReliefGroove& gr : p.ports.grooves)
    for (double x :
         {gr.delivery ? 1.0 : 0.0, gr.tip_angle_ref_rad, gr.length_rad, gr.area_m2, gr.ramp_rad})
      put(k, x);
  put(k, p.ports.vane_half_angle_rad);
  put_geometry(k, p.geometry);
  put(k, o.dphi_deg);
  return k;
}

TableCache::TableCache(size_t max_bytes) : max_bytes_(max_bytes) {}

TableCache& TableCache::process() {
  static TableCache cache;
  return cache;
}

TableCache::RowEntry& TableCache::row_entry(const PumpGeometry& g, const TableOptions& o) {
  const std::string key = geometry_key(g, o);
  auto it = rows_.find(key);
  if (it == rows_.end()) {
    // Cheap: validates and allocates the row index; rows are computed on first use.
    it = rows_.emplace(key, RowEntry{std::make_shared<const GeometryRows>(g, o), nullptr, 0}).first;
    ++counts_.row_sets;
  }
  it->second.last_use = ++tick_;
  evict_rows(key);
  return it->second;
}

void TableCache::evict_rows(const std::string& keep) {
  for (;;) {
    size_t total = 0;
    for (const auto& [k, e] : rows_) total += e.rows->bytes();
    if (total <= max_bytes_ || rows_.size() <= 1) return;
    auto victim = rows_.end();
    for (auto it = rows_.begin(); it != rows_.end(); ++it)
      if (it->first != keep &&
          (victim == rows_.end() || it->second.last_use < victim->second.last_use))
        victim = it;
    if (victim == rows_.end()) return;
    evicted_rows_built_ += victim->second.rows->rows_built();
    evicted_blocks_built_ += victim->second.rows->blocks_built();
    evicted_build_s_ += victim->second.rows->build_s();
    ++counts_.evicted_row_sets;
    rows_.erase(victim);
  }
}

std::shared_ptr<const GeometryRows> TableCache::rows(const PumpGeometry& g, const TableOptions& o) {
  std::lock_guard lock(mu_);
  return row_entry(g, o).rows;
}

template <class T>
std::shared_ptr<TableCache::Slot<T>> TableCache::slot(SlotMap<T>& m, std::string key, size_t max) {
  auto it = m.find(key);
  if (it == m.end()) {
    if (m.size() >= max) {
      auto victim = m.begin();
      for (auto v = m.begin(); v != m.end(); ++v)
        if (v->second.last_use < victim->second.last_use) victim = v;
      m.erase(victim);
    }
    it = m.emplace(std::move(key), SlotEntry<T>{std::make_shared<Slot<T>>(), 0}).first;
  }
  it->second.last_use = ++tick_;
  return it->second.slot;
}

std::shared_ptr<const GeometryTables> TableCache::geometry(const Case& c) {
  std::shared_ptr<const GeometryRows> rows;
  std::shared_ptr<Slot<GeometryTables>> s;
  {
    std::lock_guard lock(mu_);
    ++counts_.geometry_requests;
    RowEntry& e = row_entry(c.pump->geometry, c.run.tables);
    if (c.stator.kind != StatorMode::Kind::kLocked) {
      if (!e.full) e.full = std::make_shared<const GeometryTables>(e.rows);
      return e.full;
    }
    rows = e.rows;
    std::string key = geometry_key(c.pump->geometry, c.run.tables);
    put(key, c.op.beta);
    s = slot(blends_, std::move(key), kMaxBlends);
  }
  // Outside the lock, once per beta: the two rows around it (built once, shared) and the blend.
  std::call_once(s->once, [&] {
    s->table = std::make_shared<const GeometryTables>(std::move(rows), c.op.beta, c.op.beta);
    blend_builds_.fetch_add(1);
  });
  return s->table;
}

std::shared_ptr<const AreaTable> TableCache::areas(const Pump& p, const TableOptions& o) {
  if (!p.has_port_plate) return build_area_table(p, o);  // the pump's own area file
  std::shared_ptr<Slot<AreaTable>> s;
  {
    std::lock_guard lock(mu_);
    ++counts_.area_requests;
    s = slot(areas_, area_key(p, o), kMaxAreaTables);
  }
  // Built outside the lock, once per key; a build that throws leaves the slot to the next caller.
  std::call_once(s->once, [&] {
    s->table = build_area_table(p, o);
    area_builds_.fetch_add(1);
  });
  return s->table;
}

TableCacheStats TableCache::stats() const {
  std::lock_guard lock(mu_);
  TableCacheStats s = counts_;
  s.area_builds = area_builds_.load();
  s.blends_built = blend_builds_.load();
  s.rows_built = evicted_rows_built_;
  s.blocks_built = evicted_blocks_built_;
  s.rows_build_s = evicted_build_s_;
  for (const auto& [k, e] : rows_) {
    s.rows_built += e.rows->rows_built();
    s.blocks_built += e.rows->blocks_built();
    s.rows_build_s += e.rows->build_s();
    s.bytes += e.rows->bytes();
  }
  return s;
}

void TableCache::clear() {
  std::lock_guard lock(mu_);
  rows_.clear();
  areas_.clear();
  blends_.clear();
  counts_ = {};
  area_builds_.store(0);
  blend_builds_.store(0);
  evicted_rows_built_ = 0;
  evicted_blocks_built_ = 0;
  evicted_build_s_ = 0;
}

}  // namespace vdvp::engine
