#include "words.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>

namespace ilbert::web {

namespace {

using json = nlohmann::json;

const FeatureSpec* find_feature(const Pipeline& p, const std::string& name) {
  const int i = p.feature_index(name);
  return i < 0 ? nullptr : &p.features[static_cast<std::size_t>(i)];
}

bool is_length(const std::string& kind) {
  return kind == "distance" || kind == "distance_xy" || kind == "distance_z" || kind == "clearance";
}
bool is_truth(const std::string& kind) { return kind == "contact" || kind == "containment"; }

std::string spaced(std::string s) {
  for (char& c : s)
    if (c == '_' || c == '.') c = ' ';
  return s;
}

std::string capitalised(std::string s) {
  if (!s.empty() && s[0] >= 'a' && s[0] <= 'z') s[0] = static_cast<char>(s[0] - 'a' + 'A');
  return s;
}

/// A range's bound: an open bound (infinite) has no number a person reads.
bool finite(double v) { return std::isfinite(v); }

}  // namespace

std::string short_number(double v) {
  if (!std::isfinite(v)) return "?";
  const double a = std::fabs(v);
  char buf[32];
  if (a >= 1000) {
    // Three significant digits, the rest zeros.
    const double step = std::pow(10.0, std::floor(std::log10(a)) - 2);
    std::snprintf(buf, sizeof buf, "%.0f", std::round(v / step) * step);
  } else if (a >= 99.95) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.1f", v);
  }
  std::string s = buf;
  if (s.size() > 2 && s.compare(s.size() - 2, 2, ".0") == 0) s.resize(s.size() - 2);
  if (s == "-0") s = "0";
  return s;
}

Words::Words(const Pipeline& pipeline) : p_(pipeline) {}

std::string Words::entity(const std::string& name) const {
  static const std::map<std::string, std::string> hand{{"hand.wrist", "the hand"},
                                                       {"hand", "the hand"},
                                                       {"hand.thumb", "the thumb"},
                                                       {"hand.index", "the index finger"}};
  if (auto it = hand.find(name); it != hand.end()) return it->second;
  return "the " + spaced(name);
}

std::string Words::feature(const std::string& name) const {
  const FeatureSpec* f = find_feature(p_, name);
  if (!f) return spaced(name);
  if (!f->says.empty()) return f->says;
  const std::string a = f->of.empty() ? "it" : entity(f->of[0]);
  const std::string b = f->of.size() > 1 ? entity(f->of[1]) : "";
  if (f->kind == "distance") return "how far " + a + " is from " + b;
  if (f->kind == "distance_xy") return "how far " + a + " is from " + b + ", sideways";
  if (f->kind == "distance_z") return "how high " + a + " is above " + b;
  if (f->kind == "velocity") return "how fast " + a + " moves";
  if (f->kind == "clearance") return "the gap between " + a + " and " + b;
  if (f->kind == "contact") return "whether " + a + " touches " + b;
  if (f->kind == "containment") return "whether " + a + " is inside " + b;
  return spaced(name);
}

std::string Words::action(const std::string& name) const {
  const int i = p_.action_index(name);
  if (i >= 0 && !p_.actions[static_cast<std::size_t>(i)].label.empty())
    return p_.actions[static_cast<std::size_t>(i)].label;
  // A skill's binding "pick(obj=red)": its skill name and values.
  std::string s;
  for (char c : name) s += (c == '(' || c == ')' || c == ',' || c == '=') ? ' ' : c;
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return capitalised(spaced(s));
}

double Words::scaled(const std::string& feature, double v) const {
  const FeatureSpec* f = find_feature(p_, feature);
  if (f && (is_length(f->kind) || f->kind == "velocity")) return v * 100.0;
  return v;
}

std::string Words::unit(const std::string& feature) const {
  const FeatureSpec* f = find_feature(p_, feature);
  if (!f) return "";
  if (is_length(f->kind)) return "cm";
  if (f->kind == "velocity") return "cm/s";
  return "";
}

std::string Words::value(const std::string& feature, double v) const {
  const FeatureSpec* f = find_feature(p_, feature);
  if (!std::isfinite(v)) return "unknown";
  if (f && is_truth(f->kind)) return v >= 0.5 ? "yes" : "no";
  const std::string u = unit(feature);
  return short_number(scaled(feature, v)) + (u.empty() ? "" : " " + u);
}

std::string Words::range(const std::string& feature, const Range& r) const {
  const FeatureSpec* f = find_feature(p_, feature);
  if (f && is_truth(f->kind)) {
    if (r.lo >= 0.5) return "yes";
    if (r.hi < 0.5) return "no";
    return "yes or no";
  }
  const std::string u = unit(feature);
  const std::string tail = u.empty() ? "" : " " + u;
  if (!finite(r.lo) && !finite(r.hi)) return "any value";
  if (!finite(r.lo)) return "up to " + short_number(scaled(feature, r.hi)) + tail;
  if (!finite(r.hi)) return "at least " + short_number(scaled(feature, r.lo)) + tail;
  const std::string lo = short_number(scaled(feature, r.lo));
  const std::string hi = short_number(scaled(feature, r.hi));
  if (lo == hi) return "about " + lo + tail;
  return lo + " to " + hi + tail;
}

std::vector<std::string> Words::facts(const std::vector<std::string>& facts) const {
  // Per pair the strongest of the relations the simulator lists for it.
  std::map<std::pair<std::string, std::string>, std::set<std::string>> pairs;
  std::vector<std::pair<std::string, std::string>> order;
  std::vector<std::string> out;
  for (const auto& fact : facts) {
    std::vector<std::string> parts;
    std::size_t start = 0;
    for (std::size_t at; (at = fact.find(':', start)) != std::string::npos; start = at + 1)
      parts.push_back(fact.substr(start, at - start));
    parts.push_back(fact.substr(start));
    if (parts.size() == 1 && parts[0] == "open") {
      out.push_back("the gripper is open");
    } else if (parts.size() == 2 && parts[0] == "held") {
      out.push_back("the hand holds " + entity(parts[1]));
    } else if (parts.size() == 3) {
      const auto key = std::make_pair(parts[1], parts[2]);
      if (!pairs.count(key)) order.push_back(key);
      pairs[key].insert(parts[0]);
    }
  }
  // A part of an entity (the can's floor) says nothing its entity does not.
  auto part = [&](const std::string& name) {
    for (const auto& e : p_.entities)
      if (name.size() > e.name.size() + 1 && name.rfind(e.name + "_", 0) == 0) return true;
    return false;
  };
  for (const auto& key : order) {
    if (part(key.first) || part(key.second)) continue;
    const auto& rel = pairs[key];
    const std::string a = entity(key.first), b = entity(key.second);
    const std::string is = a + " is ";
    if (rel.count("in"))
      out.push_back(is + "in " + b);
    else if (rel.count("on"))
      out.push_back(is + "on " + b);
    else if (rel.count("clear_over"))
      out.push_back(is + "right over " + b);
    else if (rel.count("above"))
      out.push_back(is + "just above " + b);
    else if (rel.count("near"))
      out.push_back(is + "at " + b);
    else if (rel.count("over"))
      out.push_back(is + "high over " + b);
  }
  return out;
}

json Words::features_json() const {
  json out = json::array();
  for (const auto& f : p_.features)
    out.push_back({{"name", f.name},
                   {"says", feature(f.name)},
                   {"unit", unit(f.name)},
                   {"scale", scaled(f.name, 1.0)},
                   {"truth", is_truth(f.kind)}});
  return out;
}

json Words::actions_json() const {
  json out = json::array();
  for (const auto& a : p_.actions)
    out.push_back({{"name", a.name}, {"label", action(a.name)}, {"info", a.info}});
  return out;
}

std::string Words::answered(const Question& q, bool yes, const std::string& act) const {
  const std::string label = q.action.empty() ? "" : action(q.action);
  switch (q.kind) {
    case Question::Kind::ConfirmNextAction:
      if (q.action.empty())
        return yes ? "You said the task is done." : "You said the task is not done yet.";
      return yes ? "You said " + label + " is the right next step."
                 : "You said " + label + " is not the right next step.";
    case Question::Kind::ActionSucceeded:
      return yes ? "You said " + label + " succeeded." : "You said " + label + " did not succeed.";
    case Question::Kind::ChooseAction:
      if (act == kTaskDone) return "You said the task is already done.";
      if (act.empty()) return "You chose to show the robot what to do.";
      return "You chose " + action(act) + ".";
    case Question::Kind::Demonstrate:
      return "You showed the robot what to do.";
    case Question::Kind::Contradiction:
      return yes ? "You said your new answer stands." : "You said your earlier answer stands.";
  }
  return "";
}

json Words::question(const Question& q, const std::vector<std::pair<std::string, Range>>& failing,
                     const std::string& previous) const {
  auto value_of = [&](const std::string& f) {
    for (std::size_t i = 0; i < q.feature_names.size() && i < q.feature_values.size(); ++i)
      if (q.feature_names[i] == f) return q.feature_values[i];
    return std::numeric_limits<double>::quiet_NaN();
  };
  json bars = json::array();
  std::string
      seen;  // "how far the lid is from the can is 0 cm (in your demonstrations 94 to 96 cm)"
  for (const auto& [f, r] : failing) {
    const double v = value_of(f);
    auto num = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
    bars.push_back({{"feature", f},
                    {"says", feature(f)},
                    {"value", value(f, v)},
                    {"range", range(f, r)},
                    {"v", num(scaled(f, v))},
                    {"lo", num(scaled(f, r.lo))},
                    {"hi", num(scaled(f, r.hi))},
                    {"unit", unit(f)}});
    if (seen.empty())
      seen = capitalised(feature(f)) + " is " + value(f, v) + "; in your demonstrations it was " +
             range(f, r) + ".";
  }
  const std::string label = q.action.empty() ? "" : action(q.action);
  std::string text, ask;
  switch (q.kind) {
    case Question::Kind::ConfirmNextAction:
      if (q.action.empty()) {
        text =
            "The robot thinks the task may be done, but it looks different from the end of "
            "your demonstrations.";
        ask = "Is the task done?";
      } else {
        text = "The robot wants to do “" + label +
               "” next, but the scene differs from your "
               "demonstrations.";
        ask = "Is “" + label + "” the right next step?";
      }
      break;
    case Question::Kind::ActionSucceeded:
      text = "The robot finished “" + label +
             "”, but the result looks different from your "
             "demonstrations.";
      ask = "Did “" + label + "” succeed?";
      break;
    case Question::Kind::ChooseAction:
      text = previous.empty() ? "The robot needs to know what to do next." : previous;
      ask = "What should the robot do now?";
      break;
    case Question::Kind::Demonstrate:
      text = "None of the steps the robot knows gets it on from here.";
      ask = q.action.empty() ? "Please show it what to do, up to the end of the task."
                             : "Please show it what to do, up to and including “" + label + "”.";
      break;
    case Question::Kind::Contradiction:
      text =
          "Earlier, in a situation the robot cannot tell apart from this one, you answered "
          "differently.";
      ask = "Does your new answer stand?";
      break;
  }
  if (!seen.empty()) text += " " + seen;
  json options = json::array();
  if (q.kind == Question::Kind::ChooseAction || q.kind == Question::Kind::Demonstrate)
    for (const auto& a : p_.actions) {
      const bool learned = std::find(q.options.begin(), q.options.end(), a.name) != q.options.end();
      options.push_back(
          {{"name", a.name}, {"label", action(a.name)}, {"info", a.info}, {"learned", learned}});
    }
  json out{{"text", text}, {"ask", ask}, {"failing", bars}, {"options", options}};
  if (!q.suggestion.empty()) out["suggestion"] = action(q.suggestion);
  return out;
}

json Words::history(const json& r) const {
  const std::string failure = r.value("failure", "");
  const std::string act = r.value("action", "");
  const std::string label = act.empty() ? "" : action(act);
  std::string title;
  if (failure == "undo") {
    title = "Undid change " + std::to_string(r.value("undoes", -1L));
  } else if (failure == "imported") {
    title = "The model as it was brought in";
  } else {
    if (failure == "pre_condition")
      title = label + " could not start";
    else if (failure == "post_condition")
      title = label + " ended differently than in your demonstrations";
    else if (failure == "goal_condition")
      title = "The end of the task looked different than in your demonstrations";
    else if (failure == "unseen_state")
      title = "A situation your demonstrations never showed";
    else if (failure == "livelock")
      title = "The robot kept going back to " + (label.empty() ? "a step" : label);
    else
      title = "A change";
    const std::string res = r.value("resolution", "");
    static const std::map<std::string, std::string> how{
        {"widen_pre", "the robot now starts the step in this situation too"},
        {"adapt_post", "the robot now takes this result as a success"},
        {"adapt_goal", "the robot now takes this as the task done"},
        {"grow", "the robot learned new steps from your demonstrations"},
        {"retry", "the robot runs the step again"},
        {"backtrack_post", "the robot now goes on to the step you chose"},
        {"follow_confirmed", "widened as you confirmed before"}};
    if (auto it = how.find(res); it != how.end()) title += ": " + it->second;
  }
  json lines = json::array();
  static const std::map<std::string, std::string> when{
      {"pre", "before it starts"}, {"post", "when it is done"}, {"goal", "at the end"}};
  for (const auto& c : r.value("changes", json::array())) {
    const std::string f = c.value("feature", "");
    const std::string side = c.value("side", "");
    const std::string a = c.value("action", "");
    auto as_range = [](const json& j) {
      // history.jsonl writes bounds as strings ("0.465", "inf", "-inf").
      auto bound = [](const json& b) {
        if (b.is_number()) return b.get<double>();
        if (b.is_string()) {
          const std::string t = b.get<std::string>();
          if (t == "inf") return std::numeric_limits<double>::infinity();
          if (t == "-inf") return -std::numeric_limits<double>::infinity();
          try {
            return std::stod(t);
          } catch (const std::exception&) {
          }
        }
        return std::numeric_limits<double>::quiet_NaN();
      };
      return Range{bound(j.at(0)), bound(j.at(1))};
    };
    std::string who = a.empty() || side == "goal" ? "The task" : action(a);
    auto it = when.find(side);
    lines.push_back(who + ", " + (it != when.end() ? it->second : side) + ": " + feature(f) +
                    " may now be " + range(f, as_range(c.at("new"))) + " (was " +
                    range(f, as_range(c.at("old"))) + ")");
  }
  if (r.contains("added_actions") && !r["added_actions"].empty()) {
    std::string names;
    for (const auto& a : r["added_actions"])
      names += (names.empty() ? "" : ", ") + action(a.value("name", ""));
    lines.push_back("New steps: " + names);
  }
  return {{"title", title}, {"lines", lines}};
}

}  // namespace ilbert::web
