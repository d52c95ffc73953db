// PCL's per-pixel floor on the same depth frames as benches/frames.rs:
// OrganizedFastMesh (adaptive cut) and
// OrganizedEdgeBase (NaN boundary, occluding, occluded; depth discontinuity
// 0.02 x depth, 50 pixels), each timed per frame on one core, compute only
// (the cloud is built from the 16-bit PNG before the clock starts), in thread
// CPU time (the machine is shared; lacuna's report timings are thread CPU too)
// and in wall time.
//
// Built and run by benches/pcl_compare.sh only when Debian's libpcl-dev is
// installed. Usage: pcl_frames FX FY CX CY frame.depth.png...
// Prints one line per frame:
// "<file> <mesh CPU ms> <edges CPU ms> <triangles> <edge pixels> <mesh wall ms> <edges wall ms>".

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <vector>

#include <pcl/features/organized_edge_detection.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/surface/organized_fast_mesh.h>
#include <png.h>

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// This thread's CPU time, milliseconds.
static double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

// A 16-bit grayscale PNG (millimetres, 0 = no reading) as an organized cloud.
static Cloud::Ptr read_depth(const char* path, double fx, double fy, double cx, double cy) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path)) {
    std::fprintf(stderr, "%s: %s\n", path, image.message);
    std::exit(1);
  }
  image.format = PNG_FORMAT_LINEAR_Y;  // 16-bit linear gray, host byte order
  std::vector<png_uint_16> depth(PNG_IMAGE_SIZE(image) / 2);
  if (!png_image_finish_read(&image, nullptr, depth.data(), 0, nullptr)) {
    std::fprintf(stderr, "%s: %s\n", path, image.message);
    std::exit(1);
  }
  const int w = image.width, h = image.height;
  Cloud::Ptr cloud(new Cloud(w, h));
  cloud->is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const float z = depth[v * w + u] / 1000.0f;
      auto& q = cloud->at(u, v);
      if (z > 0.0f) {
        q.x = static_cast<float>((u - cx) * z / fx);
        q.y = static_cast<float>((v - cy) * z / fy);
        q.z = z;
      } else {
        q.x = q.y = q.z = nan;
      }
    }
  }
  return cloud;
}

int main(int argc, char** argv) {
  if (argc < 6) {
    std::fprintf(stderr, "usage: %s FX FY CX CY frame.png...\n", argv[0]);
    return 2;
  }
  const double fx = std::atof(argv[1]), fy = std::atof(argv[2]);
  const double cx = std::atof(argv[3]), cy = std::atof(argv[4]);
  for (int i = 5; i < argc; ++i) {
    Cloud::Ptr cloud = read_depth(argv[i], fx, fy, cx, cy);

    auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_ms();
    pcl::OrganizedFastMesh<pcl::PointXYZ> mesher;
    mesher.setInputCloud(cloud);
    mesher.setTriangulationType(pcl::OrganizedFastMesh<pcl::PointXYZ>::TRIANGLE_ADAPTIVE_CUT);
    mesher.setTrianglePixelSize(1);
    std::vector<pcl::Vertices> polygons;
    mesher.reconstruct(polygons);
    auto t1 = std::chrono::steady_clock::now();
    const double c1 = cpu_ms();

    pcl::OrganizedEdgeBase<pcl::PointXYZ, pcl::Label> edges;
    edges.setInputCloud(cloud);
    edges.setDepthDisconThreshold(0.02f);
    edges.setMaxSearchNeighbors(50);
    edges.setEdgeType(edges.EDGELABEL_NAN_BOUNDARY | edges.EDGELABEL_OCCLUDING |
                      edges.EDGELABEL_OCCLUDED);
    pcl::PointCloud<pcl::Label> labels;
    std::vector<pcl::PointIndices> label_indices;
    edges.compute(labels, label_indices);
    auto t2 = std::chrono::steady_clock::now();
    const double c2 = cpu_ms();

    size_t edge_pixels = 0;
    for (const auto& l : label_indices) edge_pixels += l.indices.size();
    const auto ms = [](auto a, auto b) {
      return std::chrono::duration<double, std::milli>(b - a).count();
    };
    std::printf("%s %.3f %.3f %zu %zu %.3f %.3f\n", argv[i], c1 - c0, c2 - c1, polygons.size(),
                edge_pixels, ms(t0, t1), ms(t1, t2));
  }
  return 0;
}
