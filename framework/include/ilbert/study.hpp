// The paper's user study (§4.3) in simulation: `ilbert eval study`.
//
// Per simulated participant: demonstrations from the pipeline's demo source
// with the study's profile; the study's classifier trained leave-one-
// participant-out on the others (Tables 1-2); a tree learned from the true
// labels and one from the classifier's (Figure 7A); a first run refined by the
// teacher and a second run of the refined model (Table 4); reactivity trials
// (Figure 10) and the lid extension (Figure 11). Results are plain data, so
// the outputs of shards (participant ranges) merge into those of one run.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "ilbert/pipeline.hpp"
#include "ilbert/plugin_registry.hpp"
#include "ilbert/progress.hpp"
#include "ilbert/refinement.hpp"
#include "ilbert/session.hpp"

namespace ilbert {

/// The study's default robot_observation_noise: the humanlike profile's
/// object jitter (plugins/tabletop_common/humanlike.yaml, tracking.object).
inline constexpr double kDefaultRobotObservationNoise = 0.002;

/// The paper's figures for the task (`study.paper`), printed beside the
/// measured ones. Data of the pipeline, not of the code: only the task the
/// paper studied has them, and a report prints a paper value only where one
/// is given here. Counts are of `participants`.
struct StudyReference {
  int participants = 0;  // the paper's cohort; 0: no reference figures at all
  /// Figure 7A's counts by step: segmentation_exact, bt_classifier_labels,
  /// bt_true_labels, first_run_own_tree, first_run_fallback, task_done.
  std::map<std::string, int> figure7a;
  /// Table 4's changes per participant: first_pre, first_post, second_pre,
  /// second_post.
  std::map<std::string, double> changes;
  /// Table 4's totals per action (or `goal`): {pre first, pre second, post
  /// first, post second}; -1 where the paper gives none.
  std::map<std::string, std::vector<int>> table4;
  /// Tables 1 and 2 per classifier: acc_train, acc_test, f1_train, f1_test,
  /// precision, recall.
  std::map<std::string, std::map<std::string, double>> table1, table2;
  std::string table2_cohort;          // what the paper's Table 2 added
  std::string reactivity, extension;  // what the paper shows of Figures 10 and 11
  bool empty() const { return participants == 0; }
  bool operator==(const StudyReference& o) const;
};

/// A group of Table 2's added participants (`study.extended`, §4.3.1).
struct ExtendedGroup {
  std::string description;  // what its demonstrations show (the report's words)
  int participants = 0;
  int demos_per_participant = 0;  // 0: the study's
  std::string profile;            // empty: the study's
  /// Merged over stages.demos.params (e.g. the task's variant with the lid
  /// on the can at the start; participant ids of their own).
  YAML::Node demo_params;
  SourceLocation where;
};

/// The pipeline's `study:` block (schemas/pipeline.schema.json, docs/results.md).
struct StudySpec {
  std::string profile;  // demo source profile of the simulated participants
  std::string teacher;  // teacher plugin; empty = stages.teacher
  /// Merged over the teacher's stage params for the study's refined runs
  /// (each participant's error model); holds `profile` = the study's profile
  /// when the teacher has that param and the block names none, so a
  /// participant's extra demonstrations are made like their first ones.
  YAML::Node teacher_params;
  int demos_per_participant = 3;
  StageSpec segmenter;              // the trainable segmenter of Tables 1-2 and Figure 7A
  std::vector<std::string> models;  // the classifiers of Tables 1-2 (first = Figure 7A's
                                    // unless the segmenter names one of them)
  std::string classifier;           // the segmenter's classifier (Figure 7A)
  std::string scenario;             // of the first and second runs; empty = none
  std::string reactivity_scenario;  // Figure 10; empty = none
  int reactivity_trials = 1;        // per participant
  std::string extension_scenario;   // Figure 11; empty = none
  /// The task's action set (§4.3.1): a tree is built only if it holds every
  /// one (`study.actions`; default every action of the pipeline).
  std::vector<std::string> actions;
  /// The sd of the tracking noise on every position the robot observes in
  /// the study's runs (`study.robot_observation_noise`), set as the
  /// backend's `observation_noise` param; < 0: the backend's own.
  double robot_observation_noise = -1;
  /// The fallback tree's demonstrator (`study.fallback`): a profile and
  /// demo-source params merged over stages.demos.params (a person who makes
  /// no mistake: the study's profile with its imperfection rates 0).
  std::string fallback_profile;
  YAML::Node fallback_demo_params;
  StudyReference reference;  // `study.paper`; empty: the paper has no figures for the task
  /// Table 2's added participants, in order (`eval study --extended`);
  /// empty: the pipeline has no Table 2.
  std::vector<ExtendedGroup> extended;
};

/// Reads and checks the `study:` block. Throws InputError naming the file and
/// place if the pipeline has none, a scenario is not one of the pipeline's,
/// the segmenter plugin is unknown or its params are wrong.
StudySpec study_spec(const Pipeline& pipeline, const PluginRegistry& registry);

/// Throws InputError naming `where` if a model is not a value of the
/// segmenter's `classifier` param.
void check_study_models(const StudySpec& spec, const PluginRegistry& registry,
                        const std::string& where);

/// The paper's eight classifiers (Table 1), as values of opencv_ml_window's
/// `classifier` param, in the paper's order.
const std::vector<std::string>& table1_models();

struct FrameScoreMeans {
  double accuracy = 0, f1 = 0, precision = 0, recall = 0;
};

/// One leave-one-participant-out fold of one classifier.
struct SegmentationFold {
  std::string cohort;  // "base" (Table 1) or "extended" (Table 2)
  std::string model;
  int participant = 0;  // 0-based index in the cohort
  FrameScoreMeans train, test, test_decoded;
  int demos = 0, exact_argmax = 0, exact_decoded = 0;  // held-out demonstrations
};

/// One refined execution (Table 4 counts; asked and followed changes both).
struct StudyRunResult {
  bool ran = false;  // false: no model to run
  bool success = false;
  std::uint64_t start_seed = 0;
  int pre = 0, post = 0, followed = 0, questions = 0, grown = 0;
  int propagated = 0, retries = 0;  // of pre + post, the adjacency step's; actions run again
  /// Every change of the run: ranges (asked, followed, propagated) and retries.
  int total() const { return pre + post + retries; }
  /// The user's slips and what the engine made of them (RefinementReport).
  int undone = 0, contradictions = 0, info_requests = 0;
  ChangeTable table;
  std::string failure;
};

/// A reactivity trial (Figure 10, §4.3.5): the refined tree without a
/// teacher, from a start state it does the task from when nothing disturbs
/// it, with the reactivity scenario's disturbance.
struct ReactivityTrial {
  std::uint64_t start_seed = 0;  // the start state used (the last one drawn)
  int draws = 0;                 // start states drawn to find one the tree handles
  bool handled = false;          // one was found; else the trial did not run
  bool reached = false;          // the disturbance happened (Backend::disturbances)
  bool done = false;             // the task done in the disturbed run
};

struct ParticipantResult {
  int index = 0;  // 0-based in the cohort
  std::string id;
  /// Held-out demonstrations whose classifier sequence is exact: by the
  /// paper's per-frame decision (argmax) and by the segmenter's decoder;
  /// demos_exact is the one of the labels the trees were learned from.
  int demos = 0, demos_exact = 0, demos_exact_argmax = 0, demos_exact_decoded = 0;
  /// Built (the paper's criterion, §4.3.1-4.3.2): Alg. 1 and 2 return a tree
  /// whose self-simulation reaches G and which holds every action of the
  /// task's action set; *_lenient: every action the participant demonstrated.
  bool bt_true = false, bt_true_lenient = false;
  /// From the classifier's labels: built, built leniently, and the same tree
  /// as from the true labels.
  bool bt_classifier_built = false, bt_classifier_lenient = false, bt_classifier = false;
  std::string bt_true_reason, bt_classifier_reason;  // why not, if not
  /// "classifier" (the participant's own tree, built from the classifier's
  /// labels), "fallback" or "none".
  std::string model_used;
  StudyRunResult first, second;
  std::vector<ReactivityTrial> reactivity;
  StudyRunResult extension;
  bool segmentation_exact() const { return demos > 0 && demos_exact == demos; }
};

/// What one `eval study` (or a merge of shards) found.
struct StudyResults {
  std::string pipeline;  // as given on the command line
  std::string task;
  std::uint64_t seed = 1;
  int participants = 0, extended_participants = 0;
  /// Table 2's groups: "N x D: DESCRIPTION" each (participants x demonstrations).
  std::vector<std::string> extended_groups;
  std::string profile, classifier, scenario, reactivity_scenario, extension_scenario;
  std::string teacher_params;           // the study's teacher_params, as one-line YAML
  std::vector<std::string> actions;     // the task's action set (built)
  double robot_observation_noise = -1;  // < 0: the backend's own
  std::string fallback;                 // the fallback's demonstrator, as one-line YAML
  StudyReference reference;             // the paper's figures (`study.paper`), if any
  std::vector<std::string> models;
  int reactivity_trials = 0;
  int shard = 1, shards = 1;            // a merge's result is shard 1 of 1
  std::vector<ParticipantResult> rows;  // by index
  std::vector<SegmentationFold> folds;  // by cohort, model, participant
  void sort();                          // the canonical order above
};

/// One execution of the model folder `model` from start state `seed` in
/// `scenario`, refined by teacher `teacher` (empty = stages.teacher) as
/// simulated user `user`; its changes are added to `sum`, the whole report
/// copied to `report` if given. The refinement study's and `eval study`'s runs.
/// `teacher_params` are merged over the teacher's stage params (see
/// Session::make_teacher).
StudyRun refined_run(Session& session, const std::filesystem::path& model,
                     const std::string& teacher, const std::string& scenario, std::uint64_t user,
                     std::uint64_t seed, ChangeTable& sum, RefinementReport* report = nullptr,
                     const YAML::Node& teacher_params = YAML::Node());

/// The task's pipeline as the study runs the robot: the backend's
/// observation_noise set to spec.robot_observation_noise (if >= 0).
Pipeline study_run_pipeline(const Pipeline& pipeline, const StudySpec& spec);
/// The fallback demonstrator's pipeline: spec.fallback_demo_params merged
/// over stages.demos.params.
Pipeline fallback_pipeline(const Pipeline& pipeline, const StudySpec& spec);
/// An extended group's demonstrators: its demo_params merged over
/// stages.demos.params.
Pipeline extended_pipeline(const Pipeline& pipeline, const ExtendedGroup& group);

/// A tree learned for Figure 7A: `model` is set if it is built (Alg. 1 and
/// Alg. 2 returned a tree holding every demonstrated action and every action
/// of the task's action set); `lenient`: it holds every demonstrated action.
struct BuiltTree {
  std::optional<LearnedModel> model;
  bool lenient = false;
  std::string reason;  // why not built
};
BuiltTree build_tree(Session& session, const std::vector<Demonstration>& demos,
                     const std::vector<std::string>& task_actions,
                     const std::set<std::string>& demonstrated);

/// The fallback tree (§4.3.2) for the participant whose simulated user has
/// seed `user`: learned from demonstrations of spec.fallback_profile with
/// spec.fallback_demo_params (a person who makes no mistake), written to `dir`.
BuiltTree fallback_tree(const Pipeline& pipeline, const PluginRegistry& registry,
                        const StudySpec& spec, const std::filesystem::path& dir,
                        std::uint64_t user);

/// The tree a participant's runs execute, by the paper's protocol: their own
/// tree, learned from the classifier's labels, if it is built (whatever the
/// true labels give), else the fallback tree (`fallback` is called only
/// then). `model_used` says which: "classifier", "fallback" or "none".
std::optional<LearnedModel> tree_to_run(BuiltTree own, const std::function<BuiltTree()>& fallback,
                                        std::string& model_used);

/// Start states drawn per reactivity trial to find one the refined tree does
/// the task from undisturbed (the paper disturbs a tree that is carrying).
inline constexpr int kReactivityDraws = 5;

/// A participant's runs of `model` (learned or fallback) in `dir`: the first
/// run refined by the teacher, the second run of the refined model from
/// another start, the reactivity trials without a teacher and the extension
/// run with one (on a copy of the refined model). `user` is the simulated
/// user's seed; start states derive from it.
void run_participant(Session& session, const StudySpec& spec, const LearnedModel& model,
                     const std::filesystem::path& dir, std::uint64_t user, ParticipantResult& out);

/// Participants [first, last) of range `shard` (1-based) of `shards` of `n`.
std::pair<int, int> shard_range(int n, int shard, int shards);

/// How `eval study` runs its studies (one per seed).
struct CohortOptions {
  std::string pipeline_arg;   // the pipeline as the user named it (results.pipeline)
  int participants = 20;      // of the base cohort
  bool extended = false;      // Table 2 on the cohort extended by study.extended
  int threads = 0;            // worker threads; 0: the machine's cores
  int shard = 1, shards = 1;  // participant range `shard` (1-based) of `shards`
  /// Seeds first_seed..last_seed; per_seed: each study into out/seed_S and
  /// seeds.md over them, else the one study into out itself.
  std::uint64_t first_seed = 1, last_seed = 1;
  bool per_seed = false;
};

/// What one study (one seed, one shard) ran.
struct CohortRun {
  StudyResults results;
  int first = 0, last = 0;  // the shard's base participants [first, last)
  int base_jobs = 0, ext_jobs = 0, threads = 1;
  /// Training time per model over every fold (not in results.json, which
  /// holds nothing that differs between two runs of one seed).
  std::map<std::string, double> train_seconds;
};

/// --models: the classifiers of Tables 1-2 instead of the block's, the
/// study's classifier added if missing; empty: the block's. Throws InputError
/// naming `where` for a value the segmenter does not take.
void set_study_models(StudySpec& spec, const std::vector<std::string>& models,
                      const PluginRegistry& registry, const std::string& where);

/// Configures the fallback's demonstrator and, with `extended`, each group's
/// now, so a wrong trait is an input error before the cohort runs. Throws
/// InputError (also for `extended` without study.extended groups).
void check_study_demonstrators(const Pipeline& pipeline, const PluginRegistry& registry,
                               const StudySpec& spec, bool extended);

/// One study of seed `seed` into `out` (results.json, results.md and the
/// plots written there; the cohort's recordings and models under out/work).
/// `session` is of the task's pipeline.
CohortRun run_cohort_study(Session& session, const PluginRegistry& registry, const StudySpec& spec,
                           const CohortOptions& options, std::uint64_t seed,
                           const std::filesystem::path& out, Progress& progress);

/// Every seed of `options` (run_cohort_study each), and seeds.md if per_seed.
std::vector<CohortRun> run_cohort_studies(Session& session, const PluginRegistry& registry,
                                          const StudySpec& spec, const CohortOptions& options,
                                          const std::filesystem::path& out, Progress& progress);

/// Checks --out before a study writes there: absent or empty, or with
/// `force` holding only what `eval study` writes (which is then removed).
/// Throws InputError naming the folder or the entry otherwise.
void prepare_study_out(const std::filesystem::path& dir, bool force);

/// results.json, results.md and the plots of `r` into `out`, each atomically.
void write_study_outputs(const StudyResults& r, const std::filesystem::path& out);

/// The results.json in `dir`, parsed; InputError naming it if it is
/// unreadable or not a study's.
StudyResults read_study_results(const std::filesystem::path& dir);

/// `eval refinement`'s scenarios: `requested`, or every scenario of the
/// pipeline if none; InputError for one the pipeline does not declare.
std::vector<std::string> refinement_scenarios(const Pipeline& pipeline,
                                              const std::vector<std::string>& requested);
/// `eval refinement --study-users`: the study block's teacher_params (its
/// error model) without `profile`. InputError if the block has none.
YAML::Node study_users_error_model(const Pipeline& pipeline, const PluginRegistry& registry);
/// `eval refinement`'s report: per scenario the runs' means, what the users'
/// slips cost, and Table 4's changes per action and feature.
std::string refinement_study_markdown(const std::vector<StudyResult>& results);

/// results.json: everything the merge and the report need, deterministic for
/// a seed (no timing).
std::string study_results_json(const StudyResults& results);
/// Throws InputError naming `file` if `text` is not a results.json.
StudyResults parse_study_results(const std::string& text, const std::string& file);
/// Shards of one study into one: throws InputError if they are of different
/// studies, overlap, or leave participants or folds out.
StudyResults merge_study_results(std::vector<StudyResults> parts,
                                 const std::vector<std::string>& files);

/// results.md: every figure beside the paper's and the project's aims.
std::string study_markdown(const StudyResults& results);
/// `eval study --seeds`: every figure per seed, its mean and range, and the
/// aims judged on the means (the studies of one pipeline, by seed).
std::string study_seeds_markdown(const std::vector<StudyResults>& runs);
/// `eval tasks`: one row per study (a task each), Figure 7A's counts and the
/// second run's changes, for docs/results.md's per-task summary.
std::string study_tasks_markdown(const std::vector<StudyResults>& runs);
/// The plots: Figure 7A bars, Table 4 bars, Figure 10 (reactivity) bars.
std::string figure7a_svg(const StudyResults& results);
std::string table4_svg(const StudyResults& results);
std::string figure10_svg(const StudyResults& results);

}  // namespace ilbert
