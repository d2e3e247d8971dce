#include "tests/bench/pcl_baselines.h"

#include <algorithm>

#include <pcl/features/normal_3d_omp.h>
#include <pcl/keypoints/harris_3d.h>
#include <pcl/keypoints/iss_3d.h>
#include <pcl/keypoints/sift_keypoint.h>
#include <pcl/keypoints/impl/sift_keypoint.hpp>  // not instantiated in libpcl_keypoints for PointNormal
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

namespace symscan::bench {

std::vector<Eigen::Vector3f> PclNormals(const std::vector<Eigen::Vector3f>& points, int k, int threads) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) (*cloud)[i].getVector3fMap() = points[i];
  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::Normal> ne(static_cast<unsigned>(threads));
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  ne.setInputCloud(cloud);
  ne.setSearchMethod(tree);
  ne.setKSearch(k);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  std::vector<Eigen::Vector3f> out(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) out[i] = normals[i].getNormalVector3fMap();
  return out;
}

namespace {
pcl::PointCloud<pcl::PointXYZ>::Ptr ToPcl(const std::vector<Eigen::Vector3f>& points) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr c(new pcl::PointCloud<pcl::PointXYZ>);
  c->resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) (*c)[i].getVector3fMap() = points[i];
  return c;
}
pcl::PointCloud<pcl::Normal>::Ptr ToPclNormals(const std::vector<Eigen::Vector3f>& normals) {
  pcl::PointCloud<pcl::Normal>::Ptr n(new pcl::PointCloud<pcl::Normal>);
  n->resize(normals.size());
  for (std::size_t i = 0; i < normals.size(); ++i) (*n)[i].getNormalVector3fMap() = normals[i];
  return n;
}
}  // namespace

std::vector<PclKeypoint> PclHarris3D(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                                     double radius, int threads) {
  pcl::HarrisKeypoint3D<pcl::PointXYZ, pcl::PointXYZI, pcl::Normal> h(
      pcl::HarrisKeypoint3D<pcl::PointXYZ, pcl::PointXYZI, pcl::Normal>::HARRIS, static_cast<float>(radius));
  h.setInputCloud(ToPcl(points));
  h.setNormals(ToPclNormals(normals));
  h.setNonMaxSupression(true);
  h.setRefine(false);
  h.setNumberOfThreads(static_cast<unsigned>(threads));
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  h.setSearchMethod(tree);
  pcl::PointCloud<pcl::PointXYZI> out;
  h.compute(out);
  std::vector<PclKeypoint> k;
  for (const auto& p : out) k.push_back({p.getVector3fMap(), p.intensity});
  std::sort(k.begin(), k.end(), [](const PclKeypoint& a, const PclKeypoint& b) { return a.response > b.response; });
  return k;
}

std::vector<PclKeypoint> PclIss3D(const std::vector<Eigen::Vector3f>& points, const std::vector<Eigen::Vector3f>& normals,
                                  double radius, int threads) {
  pcl::ISSKeypoint3D<pcl::PointXYZ, pcl::PointXYZ, pcl::Normal> iss;
  iss.setInputCloud(ToPcl(points));
  iss.setNormals(ToPclNormals(normals));
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  iss.setSearchMethod(tree);
  iss.setSalientRadius(radius);
  iss.setNonMaxRadius(radius / 2);
  iss.setMinNeighbors(5);
  iss.setNumberOfThreads(static_cast<unsigned>(threads));
  pcl::PointCloud<pcl::PointXYZ> out;
  iss.compute(out);
  std::vector<PclKeypoint> k;
  for (const auto& p : out) k.push_back({p.getVector3fMap(), 0.f});
  return k;
}

std::vector<PclScaledKeypoint> PclSiftCurvature(const std::vector<Eigen::Vector3f>& points, double min_scale, int threads) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr xyz = ToPcl(points);
  pcl::NormalEstimationOMP<pcl::PointXYZ, pcl::PointNormal> ne(static_cast<unsigned>(threads));
  pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
  ne.setInputCloud(xyz);
  ne.setSearchMethod(tree);
  ne.setKSearch(16);
  pcl::PointCloud<pcl::PointNormal>::Ptr with_normals(new pcl::PointCloud<pcl::PointNormal>);
  ne.compute(*with_normals);
  for (std::size_t i = 0; i < points.size(); ++i) (*with_normals)[i].getVector3fMap() = points[i];
  pcl::SIFTKeypoint<pcl::PointNormal, pcl::PointWithScale> sift;
  pcl::search::KdTree<pcl::PointNormal>::Ptr tree_n(new pcl::search::KdTree<pcl::PointNormal>);
  sift.setSearchMethod(tree_n);
  sift.setScales(static_cast<float>(min_scale), 6, 4);
  sift.setMinimumContrast(0.0001f);
  sift.setInputCloud(with_normals);
  pcl::PointCloud<pcl::PointWithScale> out;
  sift.compute(out);
  std::vector<PclScaledKeypoint> k;
  for (const auto& p : out) k.push_back({p.getVector3fMap(), p.scale});
  return k;
}

}  // namespace symscan::bench
