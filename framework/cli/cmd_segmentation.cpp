// ilbert train-segmenter | eval segmentation (ilbert/segmentation_eval.hpp)
#include <chrono>
#include <set>
#include <sstream>

#include "commands.hpp"
#include "ilbert/files.hpp"
#include "ilbert/segmentation_eval.hpp"
#include "ilbert/session.hpp"
#include "ilbert/study.hpp"

namespace ilbert::cli {

namespace fs = std::filesystem;

namespace {

nlohmann::json scores_json(const FrameScores& s) {
  return {{"accuracy", s.accuracy}, {"f1", s.f1}, {"precision", s.precision}, {"recall", s.recall}};
}

nlohmann::json evaluation_json(const Evaluation& e) {
  nlohmann::json models = nlohmann::json::array();
  for (const auto& m : e.models)
    models.push_back(
        {{"model", m.model},
         {"train", scores_json(m.train)},
         {"test", scores_json(m.test)},
         {"test_decoded", scores_json(m.test_decoded)},
         {"sequence_exact", {{"argmax", m.exact_argmax}, {"decoded", m.exact_decoded}}},
         {"participants_exact",
          {{"argmax", m.participants_argmax}, {"decoded", m.participants_decoded}}},
         // What the decoder adds over the paper's per-frame argmax.
         {"decoder_gain",
          {{"f1", m.test_decoded.f1 - m.test.f1},
           {"sequence_exact", m.exact_decoded - m.exact_argmax},
           {"participants_exact", m.participants_decoded - m.participants_argmax}}},
         {"train_seconds_per_fold", m.train_seconds},
         {"confusion", {{"argmax", m.confusion_argmax}, {"decoded", m.confusion_decoded}}}});
  return {{"participants", e.participants},
          {"demonstrations", e.demonstrations},
          {"frames", e.frames},
          {"classes", e.classes},
          {"models", models}};
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

void register_train_segmenter(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = app.add_subcommand(
      "train-segmenter", "Train the pipeline's segmenter on labelled recordings and save it");
  struct Args {
    std::string pipeline, demos, out, classifier;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file")->required();
  cmd->add_option("--demos", a->demos, "Folder of labelled recordings (labels.csv)")->required();
  cmd->add_option("--out", a->out, "Model file to write")->required();
  cmd->add_option("--classifier", a->classifier,
                  "Override the segmenter's classifier param (e.g. svm_poly3)");
  cmd->callback([&opts, &run, a] {
    run = [&opts, a] {
      auto registry = load_registry(opts);
      TerminalProgress progress(opts);
      Session session(load_pipeline(a->pipeline, registry.get()), *registry, progress);
      const auto demos = load_labelled_demos(session, a->demos, progress);
      YAML::Node overrides;
      overrides["model_file"] =
          untrained_model_file();  // train from scratch, whatever the pipeline ships
      if (!a->classifier.empty()) overrides["classifier"] = a->classifier;
      auto segmenter = make_trainable_segmenter(session.pipeline(), *registry, overrides);
      std::vector<LabelledSeries> examples;
      std::set<std::string> participants;
      long frames = 0;
      for (const auto& d : demos) {
        examples.push_back(d.series);
        participants.insert(d.series.participant);
        frames += d.series.features.frames();
      }
      const auto started = std::chrono::steady_clock::now();
      segmenter->train(examples);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      segmenter->save(a->out);
      nlohmann::json j{{"ok", true},
                       {"model_file", a->out},
                       {"demonstrations", demos.size()},
                       {"participants", participants.size()},
                       {"frames", frames},
                       {"features", session.pipeline().classifier_features()},
                       {"train_seconds", seconds}};
      std::ostringstream h;
      h << "trained " << session.pipeline().stage("segmenter")->plugin << " on " << demos.size()
        << " demonstrations of " << participants.size() << " participants (" << frames
        << " frames) in " << seconds << " s -> " << a->out;
      emit(opts, j, h.str());
      return kOk;
    };
  });
}

void register_eval_segmentation(CLI::App& app, Options& opts, std::function<int()>& run) {
  auto* cmd = eval_command(app)->add_subcommand(
      "segmentation",
      "Leave-one-participant-out evaluation of the segmenter (paper Tables 1-2), with the "
      "exact-sequence shares");
  struct Args {
    std::string pipeline, demos, models, svg, confusion_model;
    int train_demos = 1;
    bool decoded_svg = false;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("PIPELINE", a->pipeline, "Pipeline YAML file (its segmenter is trained)")
      ->required();
  cmd->add_option("--demos", a->demos, "Folder of labelled recordings of several participants")
      ->required();
  cmd->add_option("--models", a->models,
                  "Comma-separated classifier params to compare (default: all eight of Table 1)");
  cmd->add_option("--svg", a->svg, "Write the confusion matrix (Figure 9A) as SVG here");
  cmd->add_option(
      "--confusion-model", a->confusion_model,
      "Model of the confusion matrix (default: svm_poly3 if evaluated, else the first)");
  cmd->add_flag("--decoded", a->decoded_svg,
                "Confusion matrix of the decoder's frames instead of the per-frame argmax");
  cmd->add_option("--train-demos", a->train_demos,
                  "Demonstrations per training participant scored for the train columns")
      ->check(positive_count());
  cmd->callback([&opts, &run, a] {
    run = [&opts, a] {
      auto registry = load_registry(opts);
      TerminalProgress progress(opts);
      Session session(load_pipeline(a->pipeline, registry.get()), *registry, progress);
      const auto demos = load_labelled_demos(session, a->demos, progress);
      EvalOptions eo;
      eo.models = a->models.empty() ? table1_models() : split_list(a->models);
      eo.train_demos = a->train_demos;
      eo.scratch = fs::temp_directory_path() /
                   ("ilbert-eval-" +
                    std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
      Evaluation e = evaluate_segmentation(session.pipeline(), *registry, demos, eo, progress);
      std::error_code ec;
      fs::remove_all(eo.scratch, ec);
      nlohmann::json j = evaluation_json(e);
      j["ok"] = true;
      std::string human = to_markdown(e);
      if (!a->svg.empty()) {
        std::string which = a->confusion_model;
        if (which.empty())
          which = std::find(eo.models.begin(), eo.models.end(), "svm_poly3") != eo.models.end()
                      ? "svm_poly3"
                      : eo.models.front();
        auto it = std::find_if(e.models.begin(), e.models.end(),
                               [&](const ModelEvaluation& m) { return m.model == which; });
        if (it == e.models.end())
          throw InputError("--confusion-model '" + which + "' was not evaluated (--models)");
        const std::string title = "Confusion matrix, " + which +
                                  (a->decoded_svg ? " + Viterbi decoder" : " per-frame argmax") +
                                  ", held-out participants";
        write_file_atomic(
            a->svg, confusion_svg(a->decoded_svg ? it->confusion_decoded : it->confusion_argmax,
                                  e.classes, title));
        j["svg"] = a->svg;
        human += "\nconfusion matrix (" + which + ") -> " + a->svg + "\n";
      }
      emit(opts, j, human);
      return kOk;
    };
  });
}

}  // namespace

void register_segmentation(CLI::App& app, Options& opts, std::function<int()>& run) {
  register_train_segmenter(app, opts, run);
  register_eval_segmentation(app, opts, run);
}

}  // namespace ilbert::cli
