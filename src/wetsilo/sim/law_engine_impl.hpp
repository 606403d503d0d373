// LawEngineOf<Model>: the LawEngine of one contact model, and law_entry<Law>,
// the registry row of a cohesion law (sim/laws.hpp). Included by sim/laws.cpp
// for the built-in laws, and by a file that adds a law of its own:
//
//   struct MyLaw { ...what contact/law_concept.hpp asks... };
//   const bool kMyLaw = wetsilo::register_law(wetsilo::law_entry<MyLaw>());
#pragma once

#include <memory>
#include <type_traits>

#include "wetsilo/contact/law_concept.hpp"
#include "wetsilo/contact/models.hpp"
#include "wetsilo/sim/force_pass_impl.hpp"
#include "wetsilo/sim/law_engine.hpp"
#include "wetsilo/sim/laws.hpp"

namespace wetsilo {

template <class M>
class LawEngineOf final : public LawEngine {
 public:
  using Law = typename M::Law;
  explicit LawEngineOf(ModelSet<M> m) : m_(std::move(m)) {}
  [[nodiscard]] std::unique_ptr<LawEngine> clone() const override { return std::make_unique<LawEngineOf>(*this); }
  [[nodiscard]] std::string_view keyword() const override { return Law::keyword; }
  [[nodiscard]] bool wet() const override { return Law::wet; }
  [[nodiscard]] bool dry_until_wet() const override { return dry_until_wet_v<Law> || !Law::wet; }
  [[nodiscard]] std::uint32_t spent_without() const override {
    if constexpr (dry_when_unflagged_v<Law>)
      return m_.particle.cohesion.makes_flags() ? 0 : Law::live_flags;
    else
      return 0;
  }
  [[nodiscard]] bool bonds_at_wetting() const override { return bonds_at_wetting_v<Law>; }
  [[nodiscard]] bool wet_walls() const override { return m_.wet_walls; }
  [[nodiscard]] std::uint32_t drawn_flag() const override { return drawn_flag_v<Law>; }
  [[nodiscard]] std::string_view drawn_name() const override { return drawn_name_v<Law>; }
  [[nodiscard]] double pair_reach() const override { return m_.particle.reach(); }
  [[nodiscard]] double wall_reach() const override { return m_.wall.reach(); }
  [[nodiscard]] double spent_pair_reach() const override { return DryModel{m_.particle.dry, {}}.reach(); }
  [[nodiscard]] double spent_wall_reach() const override { return DryModel{m_.wall.dry, {}}.reach(); }
  [[nodiscard]] std::pair<const LiquidMigration*, const LiquidMigration*> migration() const override {
    if constexpr (M::migrates_liquid)
      return {&m_.particle.cohesion.migration, &m_.wall.cohesion.migration};
    else
      return {nullptr, nullptr};
  }
  void set_wet(bool wet) override {
    m_.particle.cohesion.active = wet;
    m_.wall.cohesion.active = wet && m_.wet_walls;
  }
  ContactEvents compute_forces(ForcePass& pass, const ForceInputs& in) const override {
    // Before wetting, a law that is the dry law until then runs as the dry
    // law: the same forces, bit for bit, at the dry law's cost (the lanes
    // way for every law, and no cohesion terms in the kernel).
    // After it, a law whose flags are all gone and that makes none
    // (cohesion_spent: a bond law's bonds all broken) likewise.
    const auto as_dry = [&] { return pass.run(ModelSet<DryModel>{{m_.particle.dry, {}}, {m_.wall.dry, {}}, false}, in); };
    if constexpr (kDryBeforeWetting)
      if (!m_.particle.cohesion.active && in.params.dry_before_wetting) return as_dry();
    if constexpr (dry_when_unflagged_v<Law>)
      if (in.cohesion_spent) return as_dry();
    return pass.run(m_, in);
  }
  [[nodiscard]] std::vector<double> pair_normal_forces(const Particles& p, const ContactList& pairs,
                                                       double dt) const override {
    std::vector<double> fn(pairs.size(), 0.0);
    if (pairs.first.size() != p.size() + 1) return fn;
    ContactList scratch = pairs;  // the laws update their history: work on a copy
    const M pm = m_.particle;
    const double reach = pm.reach();
    const auto dp = pm.dry.dashpots();
    ContactEvents ev;
    double max_ov = 0.0;
    const force_detail::PairArrays pa(p, scratch);
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::uint32_t k = pairs.first[i]; k < pairs.first[i + 1]; ++k)
        fn[k] = force_detail::pair_entry(pa, i, k, pm, dp, reach, dt, ev, max_ov).fn;
    return fn;
  }
  [[nodiscard]] const ModelSet<M>& models() const { return m_; }

 private:
  static constexpr bool kDryBeforeWetting = dry_until_wet_v<Law> && !std::is_same_v<M, DryModel>;
  ModelSet<M> m_;
};

/// The engine of cohesion law `law` with the dry laws and wet_walls of spec.
template <class Law>
LawHandle make_engine(const Law& law, const ContactSpec& spec) {
  ModelSet<ContactModel<Law>> m;
  m.particle.dry = spec.particle;
  m.wall.dry = spec.wall;
  m.particle.cohesion = law;
  m.wall.cohesion = law;
  m.wet_walls = spec.wet_walls;
  return LawHandle(std::make_unique<LawEngineOf<ContactModel<Law>>>(std::move(m)));
}

/// The registry row of a cohesion law: its keyword, description, keys, and
/// how it is read and made. A law whose particles carry liquid films
/// (CapillaryBridge::wants_migration) is made as its migrating form.
template <CohesionLaw Law>
LawEntry law_entry() {
  LawEntry e;
  e.keyword = Law::keyword;
  e.description = Law::description;
  e.wet = Law::wet;
  e.keys = std::span<const LawKey>(Law::keys);
  e.make = [](LawParams& p, const ContactSpec& spec) -> LawHandle {
    const Law law = Law::read(p);
    if constexpr (requires { law.wants_migration(); })
      if (law.wants_migration()) return make_engine(law.migrating(), spec);
    return make_engine(law, spec);
  };
  e.check = [](LawParams& p) { (void)Law::read(p); };
  return e;
}

}  // namespace wetsilo
