#include "taxidyn/runway/profile.hpp"

#include <algorithm>

#include "features.hpp"
#include "iso8608.hpp"
#include "sampled_table.hpp"

namespace taxidyn::runway {

namespace {

// Builds the feature class of one variant of FeatureParams.
struct FeatureFactory {
  const std::string& name;
  std::shared_ptr<const Feature> operator()(const Am2MatParams& p) const {
    return std::make_shared<const Am2Mat>(p, name);
  }
  std::shared_ptr<const Feature> operator()(const RampParams& p) const {
    return std::make_shared<const Ramp>(p, name);
  }
  std::shared_ptr<const Feature> operator()(const CosineBumpParams& p) const {
    return std::make_shared<const CosineBump>(p, name);
  }
  std::shared_ptr<const Feature> operator()(const TabulatedParams& p) const {
    // A plain in-memory table is piecewise linear; a streamed, smooth or filtered one
    // reads its points through a window.
    if (p.streamed || p.smooth || p.highpass > 0.0) return makeSampledTable(p, name);
    return std::make_shared<const Tabulated>(p, name);
  }
  std::shared_ptr<const Feature> operator()(const Iso8608Params& p) const {
    return std::make_shared<const Iso8608>(p, name);
  }
};

}  // namespace

void Profile::add(const NamedFeature& f) { add(f, std::visit(FeatureFactory{f.name}, f.params)); }

void Profile::add(const NamedFeature& f, std::shared_ptr<const Feature> built) {
  features_.push_back(std::move(built));
  // The feature's constructor has validated the table: it has points.
  if (const auto* t = std::get_if<TabulatedParams>(&f.params)) {
    table_features_.push_back(features_.size() - 1);
    table_ends_.push_back({f.name, t->streamed ? t->last : t->x.back() + t->offset,
                           t->streamed ? t->first : t->x.front() + t->offset});
  }
}

Profile::Profile(const std::vector<NamedFeature>& features) {
  features_.reserve(features.size());
  for (const NamedFeature& f : features) add(f);
}

Profile::Profile(const std::vector<NamedFeature>& features, double y) {
  for (const NamedFeature& f : features) {
    if (f.seenAt(y)) add(f);
  }
}

std::vector<Profile> Profile::tracks(const std::vector<NamedFeature>& features, const std::vector<double>& ys) {
  std::vector<Profile> out(ys.size());
  for (const NamedFeature& f : features) {
    std::shared_ptr<const Feature> shared;  // built for the first track that sees it
    for (std::size_t t = 0; t < ys.size(); ++t) {
      if (!f.seenAt(ys[t])) continue;
      if (shared) {
        out[t].add(f, shared);
        continue;
      }
      std::shared_ptr<const Feature> built = std::visit(FeatureFactory{f.name}, f.params);
      if (built->shareable()) shared = built;
      out[t].add(f, std::move(built));
    }
  }
  return out;
}

ProfileSample Profile::evalOnPiece(double x, double x_piece) const {
  // Features superpose: heights and slopes add.
  ProfileSample sum{0.0, 0.0};
  for (const auto& f : features_) {
    const ProfileSample s = f->evalOnPiece(x, x_piece);
    sum.height += s.height;
    sum.slope += s.slope;
  }
  return sum;
}

double Profile::nextBreak(double x) const {
  // The sum has a break wherever any feature has one.
  double next = kNoBreak;
  for (const auto& f : features_) next = std::min(next, f->nextBreak(x));
  return next;
}

}  // namespace taxidyn::runway
