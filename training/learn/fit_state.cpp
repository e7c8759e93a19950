#include "fit_state.h"

#include <cstdio>
#include <fstream>
#include <sstream>

namespace hbeo::learn::fit_state {

bool write_state(const std::string& path, const State& st) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream o(tmp);
    for (const auto& kv : st) o << kv.first << "=" << kv.second << "\n";
    if (!o) return false;
  }
  return std::rename(tmp.c_str(), path.c_str()) == 0;
}

bool read_state(const std::string& path, std::map<std::string, std::string>* st) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) (*st)[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return true;
}

std::string fmt(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

std::string join_ints(const std::vector<int>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + std::to_string(v[i]);
  return s;
}

std::vector<int> split_ints(const std::string& s) {
  std::vector<int> v;
  for (const std::string& t : split_str(s)) v.push_back(std::stoi(t));
  return v;
}

std::string join_strs(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + v[i];
  return s;
}

std::vector<std::string> split_str(const std::string& s) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  std::string t;
  while (std::getline(ss, t, ',')) v.push_back(t);
  return v;
}

std::string schedule_string(const FitOptions& o) {
  std::string s = "lambda=" + fmt(o.lambda_p) + "," + fmt(o.lambda_s) + "," + fmt(o.lambda_c) +
                  " shape_loss=" + o.shape_loss + " lr=" + fmt(o.lr);
  if (o.lr_final >= 0) s += " lr_final=" + fmt(o.lr_final) + " epochs=" + std::to_string(o.epochs);
  if (!o.init_from.empty()) s += " init_from=" + o.init_from;
  if (o.mirror > 0) s += " mirror=" + fmt(o.mirror);
  if (o.real_weight != 1) s += " real_weight=" + std::to_string(o.real_weight);
  return s;
}

State run_state(const data::Dataset& ds, const FitOptions& opt, const NetConfig& cfg, const InitFrom& init,
                const std::vector<EpochStats>& history, int epochs_done, double wall_s) {
  State st;
  st.emplace_back("epochs_done", std::to_string(epochs_done));
  st.emplace_back("wall_s", fmt(wall_s));
  st.emplace_back("head", head_name(opt.head));
  st.emplace_back("channels", join_ints(cfg.channels));
  st.emplace_back("fc", std::to_string(cfg.fc));
  st.emplace_back("input", std::to_string(cfg.input));
  st.emplace_back("shape_dim", std::to_string(cfg.shape_dim));
  st.emplace_back("classes", join_strs(ds.classes));
  st.emplace_back("seed", std::to_string(opt.seed));
  st.emplace_back("batch", std::to_string(opt.batch));
  st.emplace_back("threads", std::to_string(opt.threads));
  st.emplace_back("adapter_margin", fmt(ds.adapter_margin));
  st.emplace_back("adapter_background", fmt(ds.adapter_background));
  st.emplace_back("dataset_checksum", opt.dataset_checksum);
  st.emplace_back("schedule", schedule_string(opt));
  if (!opt.init_from.empty()) {
    st.emplace_back("init_epochs", init.epochs);
    st.emplace_back("init_wall_s", init.wall_s);
    st.emplace_back("init_command", init.command);
  }
  st.emplace_back("command", opt.command);
  for (const auto& h : history) {
    std::ostringstream o;
    o.precision(9);
    o << h.loss << " " << h.pose << " " << h.shape << " " << h.cls << " " << h.val_acc << " "
      << h.val_iou << " " << h.val_mean_deg << " " << h.val_median_deg << " " << h.val_gross << " "
      << h.img_per_s << " " << h.seconds;
    st.emplace_back("epoch." + std::to_string(h.epoch - 1), o.str());
  }
  return st;
}

std::vector<EpochStats> read_history(std::map<std::string, std::string>& st, int epochs) {
  std::vector<EpochStats> history;
  for (int e = 0; e < epochs; ++e) {
    std::istringstream is(st["epoch." + std::to_string(e)]);
    EpochStats s;
    s.epoch = e + 1;
    is >> s.loss >> s.pose >> s.shape >> s.cls >> s.val_acc >> s.val_iou >> s.val_mean_deg >>
        s.val_median_deg >> s.val_gross >> s.img_per_s >> s.seconds;
    history.push_back(s);
  }
  return history;
}

void save_checkpoint(const std::string& dir, HbeoNet& net, torch::optim::Adam& adam,
                     const torch::Tensor& tmean, const torch::Tensor& tstd) {
  torch::serialize::OutputArchive a;
  net->save(a);
  a.write("target_mean", tmean);
  a.write("target_std", tstd);
  a.save_to(dir + "/checkpoint.pt.tmp");
  torch::serialize::OutputArchive o;
  adam.save(o);
  o.save_to(dir + "/optimizer.pt.tmp");
  std::rename((dir + "/checkpoint.pt.tmp").c_str(), (dir + "/checkpoint.pt").c_str());
  std::rename((dir + "/optimizer.pt.tmp").c_str(), (dir + "/optimizer.pt").c_str());
}

void load_model(const std::string& dir, HbeoNet& net, torch::Tensor* tmean, torch::Tensor* tstd) {
  torch::serialize::InputArchive a;
  a.load_from(dir + "/checkpoint.pt");
  net->load(a);
  a.read("target_mean", *tmean);
  a.read("target_std", *tstd);
}

void load_optimizer(const std::string& dir, torch::optim::Adam& adam) {
  torch::serialize::InputArchive a;
  a.load_from(dir + "/optimizer.pt");
  adam.load(a);
}

std::vector<float> to_vec(const torch::Tensor& t) {
  const auto c = t.contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

}  // namespace hbeo::learn::fit_state
