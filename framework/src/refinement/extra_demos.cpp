// Extra demonstrations from where the robot is stuck (paper §3.3.3).
#include "ilbert/demo_source.hpp"

namespace ilbert {

std::vector<std::filesystem::path> demonstrate_from(DemoSource& source, DemoRequest request,
                                                    const PoseFrame& now, bool vary,
                                                    const std::set<std::string>& keep,
                                                    Progress& progress) {
  const int count = request.demos_per_participant;
  const std::filesystem::path dir = request.out_dir;
  request.participants = 1;
  request.out_dir = dir / "from_here";
  request.demos_per_participant = vary ? 1 : count;
  request.start_entities = now.entities;
  request.start_poses = now.poses;
  std::vector<std::filesystem::path> out = source.produce(request, progress);
  if (!vary || count <= 1) return out;
  request.out_dir = dir / "scene_reset";
  request.demos_per_participant = count - 1;
  request.seed += 500;  // another draw than the first demonstration's
  request.start_entities.clear();
  request.start_poses.clear();
  for (std::size_t k = 0; k < now.entities.size() && k < now.poses.size(); ++k)
    if (keep.count(now.entities[k])) {
      request.start_entities.push_back(now.entities[k]);
      request.start_poses.push_back(now.poses[k]);
    }
  for (auto& p : source.produce(request, progress)) out.push_back(std::move(p));
  return out;
}

}  // namespace ilbert
