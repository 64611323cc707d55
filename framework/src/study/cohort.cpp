// The study's run (`eval study`, ilbert/study.hpp): the cohort's
// demonstrations, each participant's folds, trees and runs on worker
// threads, the participant range of one shard, one study per seed.
#include <algorithm>
#include <atomic>
#include <mutex>
#include <set>
#include <thread>

#include "folds.hpp"
#include "ilbert/files.hpp"
#include "ilbert/study.hpp"

namespace ilbert {

namespace fs = std::filesystem;

namespace {

/// "p01" -> 0, in the demo source's numbering; order by (length, name) so
/// p100 follows p99.
std::vector<std::string> participant_order(const std::vector<LabelledDemo>& demos) {
  std::set<std::string> ids;
  for (const auto& d : demos) ids.insert(d.series.participant);
  std::vector<std::string> out(ids.begin(), ids.end());
  std::sort(out.begin(), out.end(), [](const std::string& a, const std::string& b) {
    return a.size() != b.size() ? a.size() < b.size() : a < b;
  });
  return out;
}

Segmentation actions_only(const Segmentation& s, const Pipeline& p) {
  Segmentation out;
  for (const auto& seg : s)
    if (p.action_index(seg.action) >= 0) out.push_back(seg);
  return out;
}

struct StudyJob {
  const Pipeline* pipeline = nullptr;      // the task's, as the study runs the robot
  const Pipeline* seg_pipeline = nullptr;  // its segmenter replaced by the study's
  const PluginRegistry* registry = nullptr;
  const StudySpec* spec = nullptr;
  std::uint64_t seed = 1;
  fs::path work;
  std::vector<LabelledDemo> base, extended;  // classifier features and labels
  FoldData base_data, extended_data;
  std::vector<std::string> ids;      // participant ids of the extended cohort, in order
  std::vector<fs::path> recordings;  // every recording, by LabelledDemo id
  bool classifier_decoded = true;    // the segmenter's decoder (Figure 7A's labels)
  // Training time per model over every fold (stdout only: results.json
  // holds nothing that differs between two runs of one seed).
  mutable std::mutex timing_mutex;
  mutable std::map<std::string, double> train_seconds;
  void timed(const std::string& model, double seconds) const {
    std::lock_guard<std::mutex> lock(timing_mutex);
    train_seconds[model] += seconds;
  }
};

SegmentationFold fold_result(const FoldEvaluation& f, const std::string& cohort,
                             const std::string& model, int participant) {
  SegmentationFold out;
  out.cohort = cohort;
  out.model = model;
  out.participant = participant;
  auto scores = [](const Confusion& c) {
    const FrameScores s = frame_scores(c);
    return FrameScoreMeans{s.accuracy, s.f1, s.precision, s.recall};
  };
  out.train = scores(f.train);
  out.test = scores(f.test);
  out.test_decoded = scores(f.decoded);
  out.demos = f.demos;
  out.exact_argmax = f.exact_argmax;
  out.exact_decoded = f.exact_decoded;
  return out;
}

/// Figure 7A and the runs of base participant `i`; its folds of every model.
void study_participant(const StudyJob& job, int i, ParticipantResult& row,
                       std::vector<SegmentationFold>& folds) {
  const Pipeline& p = *job.pipeline;
  const std::string& id = job.ids[static_cast<std::size_t>(i)];
  const fs::path dir = job.work / id;
  fs::create_directories(dir);
  NoProgress quiet;
  Session session(p, *job.registry, quiet);
  row.index = i;
  row.id = id;
  std::vector<Segmentation> classifier_labels;
  std::vector<std::size_t> held_out;
  for (const auto& model : job.spec->models) {
    const FoldEvaluation f = evaluate_fold(*job.seg_pipeline, *job.registry, job.base,
                                           job.base_data, model, id, 1, dir / "fold_model.yml");
    folds.push_back(fold_result(f, "base", model, i));
    job.timed(model, f.train_seconds);
    if (model == job.spec->classifier) {
      classifier_labels = job.classifier_decoded ? f.by_decoder : f.by_argmax;
      held_out = f.held_out;
      row.demos = f.demos;
      row.demos_exact_argmax = f.exact_argmax;
      row.demos_exact_decoded = f.exact_decoded;
      row.demos_exact = job.classifier_decoded ? f.exact_decoded : f.exact_argmax;
    }
  }
  // The condition features of the participant's demonstrations, labelled
  // twice: by the annotation (labels.csv) and by the held-out classifier.
  std::vector<Demonstration> truth, by_classifier;
  std::set<std::string> demonstrated;
  for (std::size_t k = 0; k < held_out.size(); ++k) {
    const LabelledDemo& d = job.base[held_out[k]];
    const Recording rec = Recording::load(job.recordings[held_out[k]]);
    Demonstration demo = session.prepare(rec);
    demo.segments = actions_only(d.series.labels, p);
    for (const auto& s : demo.segments) demonstrated.insert(s.action);
    truth.push_back(demo);
    demo.segments = actions_only(classifier_labels[k], p);
    by_classifier.push_back(std::move(demo));
  }
  // Built: every action of the task's action set (and every demonstrated
  // one) in the tree, §4.3.1; lenient: every demonstrated one.
  BuiltTree from_truth = build_tree(session, truth, job.spec->actions, demonstrated);
  BuiltTree from_classifier = build_tree(session, by_classifier, job.spec->actions, demonstrated);
  row.bt_true = from_truth.model.has_value();
  row.bt_true_lenient = from_truth.lenient;
  row.bt_true_reason = from_truth.reason;
  row.bt_classifier_built = from_classifier.model.has_value();
  row.bt_classifier_lenient = from_classifier.lenient;
  if (!from_classifier.model) {
    row.bt_classifier_reason = from_classifier.reason;
  } else if (!row.bt_true) {
    row.bt_classifier_reason = "no tree from the true labels to compare with";
  } else if (!from_classifier.model->tree.same_structure(from_truth.model->tree)) {
    row.bt_classifier_reason = "another tree than from the true labels";
  } else {
    row.bt_classifier = true;
  }
  // One simulated user per participant and seed (kept below 2^62: seeds are
  // at most 2^63 - 1 everywhere).
  const std::uint64_t user =
      (job.seed * 1000 + static_cast<std::uint64_t>(i) + 1) & ((std::uint64_t{1} << 62) - 1);
  // The paper's protocol: the participant's own tree, from the classifier's
  // labels, is executed and refined; without one, the fallback tree, learned
  // from a person who makes no mistake (§4.3.2).
  std::optional<LearnedModel> model = tree_to_run(
      std::move(from_classifier),
      [&] { return fallback_tree(p, *job.registry, *job.spec, dir / "fallback_demos", user); },
      row.model_used);
  if (model) run_participant(session, *job.spec, *model, dir, user, row);
}

/// Runs `count` tasks on up to `threads` threads; the first exception is
/// rethrown after every thread has stopped.
void parallel_for(int count, int threads, Progress& progress, const std::string& what,
                  const std::function<void(int)>& task) {
  std::atomic<int> next{0}, done{0};
  std::exception_ptr failure;
  std::mutex m;
  auto worker = [&] {
    for (int k = next++; k < count; k = next++) {
      {
        std::lock_guard<std::mutex> lock(m);
        if (failure) return;
      }
      try {
        task(k);
      } catch (...) {
        std::lock_guard<std::mutex> lock(m);
        if (!failure) failure = std::current_exception();
        return;
      }
      std::lock_guard<std::mutex> lock(m);
      progress.update(what, ++done, count);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < std::min(threads, count); ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

/// `node` in YAML's flow style, on one line (results.json's copies of the
/// block's params).
std::string one_line_yaml(const YAML::Node& node) {
  YAML::Node flow = YAML::Clone(node);
  flow.SetStyle(YAML::EmitterStyle::Flow);
  YAML::Emitter e;
  e << flow;
  return e.c_str();
}

/// The cohort seed of Table 2's group `g` (SplitMix64 of the study's seed
/// and the group).
std::uint64_t group_seed(std::uint64_t seed, std::size_t g) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (g + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return (z ^ (z >> 31)) >> 2;  // a seed the CLI would accept too
}

}  // namespace

CohortRun run_cohort_study(Session& session, const PluginRegistry& reg, const StudySpec& spec,
                           const CohortOptions& options, std::uint64_t seed, const fs::path& out,
                           Progress& progress) {
  const CohortOptions* a = &options;
  const PluginRegistry* registry = &reg;
  const int shard = options.shard, shards = options.shards;
  CohortRun one;
  // The whole cohort, in every shard: each fold trains on the others.
  StudyJob job;
  // The robot observes with the study's tracking noise.
  const Pipeline run_pipeline = study_run_pipeline(session.pipeline(), spec);
  job.pipeline = &run_pipeline;
  job.registry = registry;
  job.spec = &spec;
  job.seed = seed;
  job.work = out / "work";
  DemoRequest req;
  req.out_dir = job.work / "cohort";
  req.participants = a->participants;
  req.demos_per_participant = spec.demos_per_participant;
  req.seed = seed;
  req.profile = spec.profile;
  session.make_demos(req);
  job.base = load_labelled_demos(session, req.out_dir.string(), progress);
  job.ids = participant_order(job.base);
  if (static_cast<int>(job.ids.size()) != req.participants)
    throw LogicError("eval study: the demo source wrote " + std::to_string(job.ids.size()) +
                     " participants, asked for " + std::to_string(req.participants));
  job.recordings = find_recordings(req.out_dir);
  // Table 2: the groups of study.extended after the base cohort, each
  // demonstrated by its own demonstrators from a seed of its own (the same
  // seed would redraw the base participants' styles).
  int extra = 0;
  if (a->extended) {
    job.extended = job.base;
    std::set<std::string> seen(job.ids.begin(), job.ids.end());
    for (std::size_t g = 0; g < spec.extended.size(); ++g) {
      const ExtendedGroup& group = spec.extended[g];
      NoProgress quiet;
      Session demonstrators(extended_pipeline(session.pipeline(), group), *registry, quiet);
      DemoRequest more;
      more.out_dir = job.work / ("cohort_extended_" + std::to_string(g + 1));
      more.participants = group.participants;
      more.demos_per_participant = group.demos_per_participant > 0 ? group.demos_per_participant
                                                                   : spec.demos_per_participant;
      more.seed = group_seed(seed, g);
      more.profile = group.profile.empty() ? spec.profile : group.profile;
      demonstrators.make_demos(more);
      std::vector<LabelledDemo> demos =
          load_labelled_demos(session, more.out_dir.string(), progress);
      const std::vector<std::string> ids = participant_order(demos);
      if (static_cast<int>(ids.size()) != group.participants)
        throw LogicError("eval study: the demo source wrote " + std::to_string(ids.size()) +
                         " participants for study.extended[" + std::to_string(g) + "], asked for " +
                         std::to_string(group.participants));
      for (const auto& id : ids)
        if (!seen.insert(id).second)
          throw InputError(group.where, "study.extended[" + std::to_string(g) +
                                            "]: participant id '" + id +
                                            "' is already one of the cohort's: give the group "
                                            "ids of its own (the demo source's participant "
                                            "prefix in demo_params)");
      job.ids.insert(job.ids.end(), ids.begin(), ids.end());
      for (auto& d : demos) job.extended.push_back(std::move(d));
      extra += group.participants;
    }
  }
  Pipeline seg_pipeline = session.pipeline();
  // Not operator=: a YAML::Node assigned over another writes into the node
  // it shares with the task's pipeline.
  seg_pipeline.stages.erase("segmenter");
  seg_pipeline.stages.emplace("segmenter", spec.segmenter);
  job.seg_pipeline = &seg_pipeline;
  job.base_data = fold_data(seg_pipeline, job.base);
  if (extra > 0) job.extended_data = fold_data(seg_pipeline, job.extended);
  std::vector<std::string> results_groups;
  for (const auto& g : a->extended ? spec.extended : std::vector<ExtendedGroup>{})
    results_groups.push_back(std::to_string(g.participants) + " x " +
                             std::to_string(g.demos_per_participant > 0
                                                ? g.demos_per_participant
                                                : spec.demos_per_participant) +
                             ": " + g.description);
  job.classifier_decoded = !(spec.segmenter.params && spec.segmenter.params["decoder"] &&
                             spec.segmenter.params["decoder"].as<std::string>() == "argmax");

  const auto [first, last] = shard_range(a->participants, shard, shards);
  const auto [ext_first, ext_last] =
      extra > 0 ? shard_range(a->participants + extra, shard, shards) : std::pair{0, 0};
  const int threads = a->threads > 0
                          ? a->threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  StudyResults results;
  results.pipeline = a->pipeline_arg;
  results.task = session.pipeline().task;
  results.seed = seed;
  results.participants = a->participants;
  results.extended_participants = extra;
  results.extended_groups = results_groups;
  results.profile = spec.profile;
  results.teacher_params = one_line_yaml(spec.teacher_params);
  results.classifier = spec.classifier;
  results.actions = spec.actions;
  results.robot_observation_noise = spec.robot_observation_noise;
  {
    YAML::Node fb(YAML::NodeType::Map);
    fb["profile"] = spec.fallback_profile;
    fb["demo_params"] = YAML::Clone(spec.fallback_demo_params);
    results.fallback = one_line_yaml(fb);
  }
  results.models = spec.models;
  results.scenario = spec.scenario;
  results.reactivity_scenario = spec.reactivity_scenario;
  results.reactivity_trials = spec.reactivity_scenario.empty() ? 0 : spec.reactivity_trials;
  results.extension_scenario = spec.extension_scenario;
  results.reference = spec.reference;
  results.shard = shard;
  results.shards = shards;
  const int base_jobs = last - first, ext_jobs = ext_last - ext_first;
  std::vector<ParticipantResult> rows(static_cast<std::size_t>(base_jobs));
  std::vector<std::vector<SegmentationFold>> folds(static_cast<std::size_t>(base_jobs + ext_jobs));
  parallel_for(base_jobs + ext_jobs, threads, progress, "study participants", [&](int k) {
    if (k < base_jobs) {
      study_participant(job, first + k, rows[static_cast<std::size_t>(k)],
                        folds[static_cast<std::size_t>(k)]);
      return;
    }
    const int i = ext_first + (k - base_jobs);
    const std::string& id = job.ids[static_cast<std::size_t>(i)];
    const fs::path scratch = job.work / ("extended_" + id);
    fs::create_directories(scratch);
    for (const auto& model : spec.models) {
      const FoldEvaluation f =
          evaluate_fold(seg_pipeline, *registry, job.extended, job.extended_data, model, id, 1,
                        scratch / "fold_model.yml");
      job.timed(model, f.train_seconds);
      folds[static_cast<std::size_t>(k)].push_back(fold_result(f, "extended", model, i));
    }
  });
  results.rows = std::move(rows);
  for (auto& f : folds)
    for (auto& x : f) results.folds.push_back(std::move(x));
  results.sort();
  write_study_outputs(results, out);
  one.results = std::move(results);
  one.first = first;
  one.last = last;
  one.base_jobs = base_jobs;
  one.ext_jobs = ext_jobs;
  one.threads = threads;
  one.train_seconds = job.train_seconds;
  return one;
}

void set_study_models(StudySpec& spec, const std::vector<std::string>& models,
                      const PluginRegistry& registry, const std::string& where) {
  if (models.empty()) return;
  spec.models = models;
  if (std::find(spec.models.begin(), spec.models.end(), spec.classifier) == spec.models.end())
    spec.models.push_back(spec.classifier);
  check_study_models(spec, registry, where);
}

void check_study_demonstrators(const Pipeline& pipeline, const PluginRegistry& registry,
                               const StudySpec& spec, bool extended) {
  {
    // The fallback's demonstrator is configured now: a wrong trait in
    // study.fallback is an input error before the cohort, not a failure
    // of the first participant without a tree.
    NoProgress quiet;
    Session fallback(fallback_pipeline(pipeline, spec), registry, quiet);
    (void)fallback.demo_source();
  }
  if (!extended) return;
  if (spec.extended.empty())
    throw InputError(SourceLocation{pipeline.file.string()},
                     "--extended: the study block has no `extended:` groups (Table 2's "
                     "added participants; docs/study.md)");
  for (const auto& g : spec.extended) {
    NoProgress quiet;
    Session demonstrators(extended_pipeline(pipeline, g), registry, quiet);
    (void)demonstrators.demo_source();
  }
}

std::vector<CohortRun> run_cohort_studies(Session& session, const PluginRegistry& registry,
                                          const StudySpec& spec, const CohortOptions& options,
                                          const fs::path& out, Progress& progress) {
  std::vector<CohortRun> runs;
  for (std::uint64_t seed = options.first_seed;; ++seed) {
    const fs::path dir = options.per_seed ? out / ("seed_" + std::to_string(seed)) : out;
    runs.push_back(run_cohort_study(session, registry, spec, options, seed, dir, progress));
    if (seed >= options.last_seed) break;
  }
  if (options.per_seed) {
    std::vector<StudyResults> all;
    for (const auto& r : runs) all.push_back(r.results);
    write_file_atomic(out / "seeds.md", study_seeds_markdown(all));
  }
  return runs;
}

}  // namespace ilbert
