#include <dlfcn.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdlib>
#include <set>
#include <sstream>

#include "ilbert/plugin_registry.hpp"

namespace ilbert {

namespace fs = std::filesystem;

/// A dlopen handle; dlclose when the last plugin instance and registry let go.
class Library {
 public:
  Library(void* handle, fs::path path) : handle_(handle), path_(std::move(path)) {}
  ~Library() {
    if (handle_) dlclose(handle_);
  }
  Library(const Library&) = delete;
  Library& operator=(const Library&) = delete;
  void* handle() const { return handle_; }

 private:
  void* handle_;
  fs::path path_;
};

void PluginDeleter::operator()(Plugin* p) const {
  if (p && destroy) destroy(p);
}

PluginRegistry::PluginRegistry() = default;
PluginRegistry::~PluginRegistry() = default;

namespace {

fs::path kernel_library_dir() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&kind_name), &info) && info.dli_fname)
    return fs::path(info.dli_fname).parent_path();
  return {};
}

/// A plugin folder is trusted code, like LD_LIBRARY_PATH: dlopen runs a
/// library's constructors before its manifest is read. A folder or library
/// anyone may write to lets anyone run code inside ilbert.
void warn_if_writable_by_others(const fs::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && (st.st_mode & S_IWOTH))
    spdlog::warn(
        "{} is writable by others: any user can make ilbert run their code (see "
        "docs/plugins.md, ILBERT_PLUGIN_PATH)",
        path.string());
}

std::string one_line(std::string s) {
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}

}  // namespace

std::vector<fs::path> PluginRegistry::default_search_path() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("ILBERT_PLUGIN_PATH")) {
    std::stringstream ss(env);
    std::string item;
    while (std::getline(ss, item, ':'))
      if (!item.empty()) dirs.emplace_back(item);
  }
  // The folder beside the kernel serves both the build tree and an install;
  // the compiled-in prefix only when the kernel was moved away from its plugins.
  fs::path beside = kernel_library_dir() / "ilbert" / "plugins";
  std::error_code ec;
  if (!beside.empty() && fs::is_directory(beside, ec))
    dirs.push_back(beside);
  else
    dirs.emplace_back(ILBERT_INSTALL_PLUGIN_DIR);
  return dirs;
}

std::unique_ptr<PluginRegistry> PluginRegistry::discover() {
  auto reg = std::make_unique<PluginRegistry>();
  std::set<fs::path> seen;
  for (const auto& dir : default_search_path()) {
    std::error_code ec;
    fs::path canon = fs::weakly_canonical(dir, ec);
    if (!seen.insert(ec ? dir : canon).second) continue;
    reg->scan(dir);
  }
  return reg;
}

void PluginRegistry::scan(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return;
  warn_if_writable_by_others(dir);
  std::vector<fs::path> libs;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".so" && (e.is_regular_file() || e.is_symlink()))
      libs.push_back(e.path());
  }
  std::sort(libs.begin(), libs.end());
  for (const auto& lib : libs) {
    warn_if_writable_by_others(lib);
    load(lib);
  }
}

bool PluginRegistry::load(const fs::path& file) {
  auto fail = [&](const std::string& reason) {
    errors_.push_back({file, one_line(reason)});
    return false;
  };
  std::error_code ec;
  fs::path path = fs::weakly_canonical(fs::absolute(file, ec), ec);
  if (!fs::exists(path, ec)) return fail("no such file");
  dlerror();
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* err = dlerror();
    return fail(std::string("cannot load as a shared library: ") +
                (err ? err : "unknown dlopen error"));
  }
  auto library = std::make_shared<Library>(handle, path);
  dlerror();
  void* sym = dlsym(handle, "ilbert_plugin_manifest");
  if (!sym)
    return fail(
        "no entry point 'ilbert_plugin_manifest' (not an ilbert plugin, or "
        "ILBERT_REGISTER_PLUGIN is missing)");
  using EntryFn = const IlbertPluginManifest* (*)();
  const IlbertPluginManifest* m = nullptr;
  try {
    m = reinterpret_cast<EntryFn>(sym)();
  } catch (const std::exception& e) {
    return fail(std::string("entry point threw: ") + e.what());
  } catch (...) {
    return fail("entry point threw a non-standard exception");
  }
  if (!m) return fail("entry point returned no manifest");
  if (m->abi_version != kAbiVersion)
    return fail("plugin ABI version " + std::to_string(m->abi_version) + ", this kernel has " +
                std::to_string(kAbiVersion) + "; rebuild the plugin against this ilbert");
  if (!m->name || !*m->name) return fail("manifest has no plugin name");
  if (!m->kind || !parse_kind(m->kind))
    return fail(std::string("plugin '") + m->name + "' has unknown kind '" +
                (m->kind ? m->kind : "") +
                "' (known: demo_source, extractor, segmenter, condition_learner, planner, backend, "
                "teacher, motion_learner)");
  if (!m->create || !m->destroy)
    return fail(std::string("plugin '") + m->name + "' has no factory");
  if (auto it = entries_.find(m->name); it != entries_.end()) {
    return fail(std::string("duplicate plugin name '") + m->name + "', already provided by " +
                find(m->name)->library.string());
  }
  const char* schema = m->params_schema ? m->params_schema : R"({"type":"object"})";
  try {
    schemas_.emplace(m->name, JsonSchema::parse(schema, path.string()));
  } catch (const InputError& e) {
    return fail(std::string("plugin '") + m->name + "': " + e.message());
  }
  entries_[m->name] = Entry{library, m};
  plugins_.push_back(
      PluginInfo{m->name, *parse_kind(m->kind), m->version ? m->version : "", path, schema});
  return true;
}

const PluginInfo* PluginRegistry::find(const std::string& name) const {
  for (const auto& p : plugins_)
    if (p.name == name) return &p;
  return nullptr;
}

std::string PluginRegistry::names_of(PluginKind kind) const {
  std::string s;
  for (const auto& p : plugins_)
    if (p.kind == kind) s += (s.empty() ? "" : ", ") + p.name;
  return s.empty() ? "none" : s;
}

const JsonSchema& PluginRegistry::schema_of(const std::string& name) const {
  return schemas_.at(name);
}

std::vector<InputError> PluginRegistry::check_params(const std::string& name,
                                                     const YAML::Node& params,
                                                     const std::string& file,
                                                     const std::string& path) const {
  if (!find(name)) return {};
  YAML::Node p = params.IsDefined() && !params.IsNull() ? params : YAML::Node(YAML::NodeType::Map);
  return schema_of(name).validate(p, file, path);
}

PluginPtr<Plugin> PluginRegistry::create_plugin(const std::string& name, PluginKind kind,
                                                const YAML::Node& params,
                                                const PluginContext& context) const {
  const PluginInfo* info = find(name);
  if (!info)
    throw InputError(context.where, "unknown " + std::string(kind_name(kind)) + " plugin '" + name +
                                        "' (known: " + names_of(kind) + ")");
  if (info->kind != kind)
    throw InputError(context.where, "plugin '" + name + "' is a " + kind_name(info->kind) +
                                        ", not a " + kind_name(kind));
  auto problems = check_params(name, params, context.where.file);
  if (!problems.empty()) throw InputErrors(std::move(problems));
  YAML::Node filled = schema_of(name).with_defaults(
      params.IsDefined() && !params.IsNull() ? params : YAML::Node(YAML::NodeType::Map));

  const Entry& entry = entries_.at(name);
  Plugin* raw = nullptr;
  try {
    raw = entry.manifest->create();
  } catch (const std::exception& e) {
    throw InputError(SourceLocation{info->library.string()},
                     "plugin '" + name + "' constructor threw: " + e.what());
  } catch (...) {
    throw InputError(SourceLocation{info->library.string()},
                     "plugin '" + name + "' constructor threw");
  }
  if (!raw)
    throw InputError(SourceLocation{info->library.string()},
                     "plugin '" + name + "' factory returned null");
  PluginPtr<Plugin> p(raw, PluginDeleter{entry.library, entry.manifest->destroy});
  try {
    p->configure(filled, context);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(context.where, "plugin '" + name + "' failed to configure: " + e.what());
  }
  return p;
}

PluginContext stage_context(const Pipeline& pipeline, const std::string& role,
                            const StageSpec* stage) {
  PluginContext ctx;
  ctx.pipeline = &pipeline;
  ctx.role = role;
  ctx.base_dir = pipeline.dir;
  ctx.where = stage ? stage->params_where : SourceLocation{};
  ctx.where.file = pipeline.file.string();
  return ctx;
}

}  // namespace ilbert
