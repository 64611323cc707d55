// One execution of a model folder, with or without a teacher
// (ilbert/refinement.hpp: execute_model_folder).
#include "ilbert/refinement.hpp"
#include "ilbert/teacher.hpp"

namespace ilbert {

ModelExecution execute_model_folder(Session& session, const std::filesystem::path& model_dir,
                                    const std::string& teacher, bool no_teacher,
                                    const ExecuteOptions& options) {
  ModelStore store = ModelStore::open(model_dir, session.pipeline());
  ModelExecution out;
  out.refined = !no_teacher && (!teacher.empty() || session.pipeline().stage("teacher"));
  if (out.refined) {
    auto t = session.make_teacher(teacher, options.scenario);
    Refiner refiner(session, store, *t);
    out.refinement = refiner.execute(options);
  } else {
    out.refinement.execution = session.execute(store.model(), options);
  }
  out.revision = store.model().revision;
  return out;
}

}  // namespace ilbert
