// The `humanlike` cohort: trait distributions read from YAML (the built-in
// humanlike.yaml, compiled in, with the pipeline's overrides) and drawn per
// participant.
#include <cmath>

#include "ilbert/schema.hpp"
#include "tabletop_common/humanlike_yaml.hpp"
#include "tabletop_common/profiles.hpp"

namespace ilbert::tabletop {

namespace {

constexpr const char* kBuiltinFile = "humanlike.yaml (built into synthetic_demos)";

double number(const YAML::Node& n, const std::string& file, const std::string& what) {
  try {
    const double v = n.as<double>();
    if (std::isfinite(v)) return v;
  } catch (const YAML::Exception&) {
  }
  throw InputError(location_of(n, file), what + ": expected a number");
}

std::pair<double, double> pair_of(const YAML::Node& n, const std::string& file,
                                  const std::string& what) {
  if (!n.IsSequence() || n.size() != 2)
    throw InputError(location_of(n, file), what + ": expected [a, b]");
  const double a = number(n[0], file, what), b = number(n[1], file, what);
  if (b < a) throw InputError(location_of(n, file), what + ": expected a <= b");
  return {a, b};
}

TraitDistribution parse_distribution(const std::string& trait, const YAML::Node& n,
                                     const std::string& file) {
  TraitDistribution d;
  d.trait = trait;
  const std::string what = "humanlike trait '" + trait + "'";
  if (n.IsScalar()) {
    d.constant = n;
  } else if (n.IsMap() && n.size() == 1 && n["uniform"]) {
    d.kind = TraitDistribution::Kind::Uniform;
    std::tie(d.a, d.b) = pair_of(n["uniform"], file, what);
  } else if (n.IsMap() && n["normal"] && n.size() <= 2 && (n.size() == 1 || n["range"])) {
    d.kind = TraitDistribution::Kind::Normal;
    const YAML::Node ms = n["normal"];
    if (!ms.IsSequence() || ms.size() != 2 || number(ms[1], file, what) < 0)
      throw InputError(location_of(ms, file), what + ": normal expects [mean, sd >= 0]");
    d.a = number(ms[0], file, what);
    d.b = number(ms[1], file, what);
    if (n["range"]) std::tie(d.lo, d.hi) = pair_of(n["range"], file, what);
  } else if (n.IsMap() && n.size() == 1 && n["chance"]) {
    d.kind = TraitDistribution::Kind::Chance;
    d.a = number(n["chance"], file, what);
    if (d.a < 0 || d.a > 1)
      throw InputError(location_of(n["chance"], file), what + ": chance must be in [0, 1]");
  } else if (n.IsMap() && n.size() == 1 && n["choice"] && n["choice"].IsMap()) {
    d.kind = TraitDistribution::Kind::Choice;
    double total = 0;
    for (const auto& kv : n["choice"]) {
      const double p = number(kv.second, file, what);
      if (p < 0) throw InputError(location_of(kv.second, file), what + ": negative probability");
      d.choices.emplace_back(kv.first.as<std::string>(), p);
      total += p;
    }
    if (d.choices.empty() || std::abs(total - 1.0) > 1e-3)
      throw InputError(location_of(n, file), what + ": choice probabilities must sum to 1");
  } else {
    throw InputError(location_of(n, file),
                     what +
                         ": expected a value, {uniform: [lo, hi]}, {normal: [mean, sd], "
                         "range: [lo, hi]}, {chance: p} or {choice: {VALUE: p, ...}}");
  }
  // Every value the distribution can give must be a valid trait value (its
  // ends for a range: a normal needs one unless it may go negative).
  auto check = [&](const YAML::Node& value, const std::string& label) {
    Profile probe;
    try {
      set_trait(probe, trait, value, file);
    } catch (const InputError& e) {
      throw InputError(location_of(n, file),
                       what + ": " + label + " is not a valid value (" + e.what() + ")");
    }
  };
  switch (d.kind) {
    case TraitDistribution::Kind::Constant: {
      Profile probe;
      set_trait(probe, trait, d.constant, file);
      break;
    }
    case TraitDistribution::Kind::Uniform:
      check(YAML::Node(d.a), "the low end");
      check(YAML::Node(d.b), "the high end");
      break;
    case TraitDistribution::Kind::Normal:
      if (d.lo < -1e299 && d.a - 6 * d.b < 0) check(YAML::Node(-1.0), "a negative draw");
      if (d.lo > -1e299) check(YAML::Node(d.lo), "the range's low end");
      if (d.hi < 1e299) check(YAML::Node(d.hi), "the range's high end");
      break;
    case TraitDistribution::Kind::Chance:
      check(YAML::Node(true), "true");
      break;
    case TraitDistribution::Kind::Choice:
      for (const auto& c : d.choices) check(YAML::Node(c.first), "'" + c.first + "'");
      break;
  }
  return d;
}

CameraTracking parse_tracking(const YAML::Node& n, const std::string& file,
                              const std::string& which, bool object) {
  CameraTracking t;
  if (!n) return t;
  if (!n.IsMap()) throw InputError(location_of(n, file), "tracking." + which + ": expected a map");
  for (const auto& kv : n) {
    const std::string key = kv.first.as<std::string>();
    const std::string what = "tracking." + which + "." + key;
    auto nonneg = [&](double& field) {
      field = number(kv.second, file, what);
      if (field < 0) throw InputError(location_of(kv.second, file), what + ": must be >= 0");
    };
    auto rate = [&](double& field) {
      nonneg(field);
      if (field > 1) throw InputError(location_of(kv.second, file), what + ": must be <= 1");
    };
    if (key == "jitter")
      nonneg(t.jitter);
    else if (key == "drift")
      nonneg(t.drift);
    else if (key == "drift_time_s") {
      nonneg(t.drift_time_s);
      if (t.drift_time_s <= 0)
        throw InputError(location_of(kv.second, file), what + ": must be > 0");
    } else if (key == "dropout_rate")
      rate(t.dropout_rate);
    else if (key == "dropout_frames") {
      const auto [a, b] = pair_of(kv.second, file, what);
      if (a < 1) throw InputError(location_of(kv.second, file), what + ": at least 1 frame");
      t.dropout_min = static_cast<int>(a);
      t.dropout_max = static_cast<int>(b);
    } else if (key == "outlier_rate")
      rate(t.outlier_rate);
    else if (key == "outlier_size")
      nonneg(t.outlier_size);
    else if (object && key == "blur_speed")
      nonneg(t.blur_speed);
    else if (object && key == "blur_loss")
      rate(t.blur_loss);
    else if (object && key == "occluded_misdetection")
      rate(t.occluded_misdetection);
    else if (object && key == "misdetection_offset")
      nonneg(t.misdetection_offset);
    else
      throw InputError(location_of(kv.first, file), "unknown key '" + what + "'");
  }
  return t;
}

}  // namespace

YAML::Node TraitDistribution::draw(Rng& rng) const {
  switch (kind) {
    case Kind::Constant:
      return constant;
    case Kind::Uniform:
      return YAML::Node(rng.uniform(a, b));
    case Kind::Normal:
      return YAML::Node(std::clamp(rng.normal(a, b), lo, hi));
    case Kind::Chance:
      return YAML::Node(rng.chance(a));
    case Kind::Choice: {
      const double u = rng.uniform();
      double sum = 0;
      for (const auto& c : choices) {
        sum += c.second;
        if (u < sum) return YAML::Node(c.first);
      }
      return YAML::Node(choices.back().first);
    }
  }
  return constant;
}

HumanlikeCohort load_humanlike_cohort(const YAML::Node& overrides, const SourceLocation& where) {
  YAML::Node builtin;
  try {
    builtin = YAML::Load(kHumanlikeYaml);
  } catch (const YAML::Exception& e) {
    throw LogicError(std::string(kBuiltinFile) + ": " + e.what());
  }
  HumanlikeCohort cohort;
  // The built-in file's entries in its order, each replaced by an override of
  // the same trait; new traits of the overrides after them.
  std::vector<std::pair<std::string, std::pair<YAML::Node, std::string>>> entries;
  for (const auto& kv : builtin["participant"])
    entries.push_back({kv.first.as<std::string>(), {kv.second, kBuiltinFile}});
  YAML::Node tracking_hand = builtin["tracking"]["hand"];
  YAML::Node tracking_object = builtin["tracking"]["object"];
  std::string hand_file = kBuiltinFile, object_file = kBuiltinFile;
  if (overrides && !overrides.IsNull()) {
    if (!overrides.IsMap())
      throw InputError(location_of(overrides, where.file), "humanlike: expected a map");
    for (const auto& kv : overrides) {
      const std::string key = kv.first.as<std::string>();
      if (key == "participant") {
        if (!kv.second.IsMap())
          throw InputError(location_of(kv.second, where.file),
                           "humanlike.participant: expected a map");
        for (const auto& t : kv.second) {
          const std::string trait = t.first.as<std::string>();
          bool replaced = false;
          for (auto& e : entries)
            if (e.first == trait) {
              e.second = {t.second, where.file};
              replaced = true;
            }
          if (!replaced) entries.push_back({trait, {t.second, where.file}});
        }
      } else if (key == "tracking") {
        if (!kv.second.IsMap())
          throw InputError(location_of(kv.second, where.file),
                           "humanlike.tracking: expected a map");
        for (const auto& t : kv.second) {
          const std::string which = t.first.as<std::string>();
          YAML::Node& target = which == "hand" ? tracking_hand : tracking_object;
          if (which != "hand" && which != "object")
            throw InputError(location_of(t.first, where.file),
                             "unknown key 'humanlike.tracking." + which + "' (hand, object)");
          if (!t.second.IsMap())
            throw InputError(location_of(t.second, where.file),
                             "humanlike.tracking." + which + ": expected a map");
          // Key by key over the built-in values.
          YAML::Node merged = YAML::Clone(target);
          for (const auto& f : t.second) merged[f.first.as<std::string>()] = f.second;
          target = merged;
          (which == "hand" ? hand_file : object_file) = where.file;
        }
      } else {
        throw InputError(location_of(kv.first, where.file),
                         "unknown key 'humanlike." + key + "' (participant, tracking)");
      }
    }
  }
  for (const auto& e : entries)
    cohort.participant.push_back(parse_distribution(e.first, e.second.first, e.second.second));
  cohort.hand = parse_tracking(tracking_hand, hand_file, "hand", false);
  cohort.object = parse_tracking(tracking_object, object_file, "object", true);
  return cohort;
}

Profile draw_humanlike_participant(const HumanlikeCohort& cohort, Rng& rng,
                                   const std::string& file) {
  Profile p = builtin_profiles().at("careful");
  p.name = "humanlike";
  p.motion = "humanlike";
  // Every distribution is drawn, in file order, whatever the others gave:
  // one trait's change does not reshuffle the rest of the cohort.
  for (const auto& d : cohort.participant) set_trait(p, d.trait, d.draw(rng), file);
  return p;
}

}  // namespace ilbert::tabletop
