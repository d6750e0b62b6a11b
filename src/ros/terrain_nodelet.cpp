#include "ir_terrain/ros/terrain_nodelet.h"

#include <cv_bridge/cv_bridge.h>
#include <sensor_msgs/image_encodings.h>
#include <pluginlib/class_list_macros.hpp>

#include "ir_terrain/common/errors.h"
#include "ir_terrain/evaluation/segmentation_evaluation.h"
#include "ir_terrain/ros/image_conversion.h"

namespace ir_terrain::ros_io {

namespace enc = sensor_msgs::image_encodings;

TerrainPipelineParams TerrainNodelet::readParams(ros::NodeHandle& pnh) const {
  TerrainPipelineParams p;
  pnh.param("radius_px", p.segmentation.radius_px, p.segmentation.radius_px);
  pnh.param("sigma_px", p.segmentation.sigma_px, p.segmentation.sigma_px);
  pnh.param("threshold", p.segmentation.threshold, p.segmentation.threshold);
  pnh.param("grid_factor", p.segmentation.grid_factor, p.segmentation.grid_factor);
  pnh.param("gain_mode", p.gain.mode, p.gain.mode);
  pnh.param("gain_low_percentile", p.gain.low_percentile, p.gain.low_percentile);
  pnh.param("gain_high_percentile", p.gain.high_percentile, p.gain.high_percentile);
  pnh.param("gain_adaptation", p.gain.adaptation, p.gain.adaptation);
  pnh.param("gain_freeze_after_frames", p.gain.freeze_after_frames, p.gain.freeze_after_frames);
  pnh.param("gain_manual_low", p.gain.manual_low, p.gain.manual_low);
  pnh.param("gain_manual_high", p.gain.manual_high, p.gain.manual_high);
  return p;
}

void TerrainNodelet::onInit() {
  ros::NodeHandle& nh = getNodeHandle();
  ros::NodeHandle& pnh = getPrivateNodeHandle();
  std::string model_path;
  pnh.param<std::string>("model", model_path, "");
  pnh.param("overlay_alpha", overlay_alpha_, overlay_alpha_);
  int queue_size = 5;
  pnh.param("queue_size", queue_size, queue_size);
  try {
    auto model = std::make_shared<learning::TerrainModel>(learning::loadModel(model_path));
    pipeline_ = std::make_unique<TerrainPipeline>(model, readParams(pnh));
    NODELET_INFO("ir_terrain: model '%s' (%s) loaded from %s", model->name.c_str(),
                 model->type().c_str(), model_path.c_str());
  } catch (const Error& e) {
    // Configuration error: say so once, loudly, and stay up without subscribing.
    NODELET_ERROR("ir_terrain: cannot start the terrain pipeline: %s (parameter ~model = '%s')",
                  e.what(), model_path.c_str());
    return;
  }
  it_ = std::make_unique<image_transport::ImageTransport>(nh);
  labels_pub_ = it_->advertise("labels", 1);
  color_pub_ = it_->advertise("labels_color", 1);
  confidence_pub_ = it_->advertise("confidence", 1);
  camera_sub_ = it_->subscribeCamera("image", queue_size, &TerrainNodelet::onImage, this);
}

void TerrainNodelet::onImage(const sensor_msgs::ImageConstPtr& image,
                             const sensor_msgs::CameraInfoConstPtr& /*info*/) {
  std::lock_guard<std::mutex> lock(mutex_);
  try {
    const cv::Mat frame = imageView(*image);
    pipeline_->process(frame, result_);
  } catch (const Error& e) {
    NODELET_ERROR_THROTTLE(5.0, "ir_terrain: frame %u at %.3f skipped: %s", image->header.seq,
                           image->header.stamp.toSec(), e.what());
    return;
  } catch (const cv::Exception& e) {
    NODELET_ERROR_THROTTLE(5.0, "ir_terrain: frame %u at %.3f skipped: OpenCV: %s",
                           image->header.seq, image->header.stamp.toSec(), e.what());
    return;
  }
  if (labels_pub_.getNumSubscribers() > 0) {
    labels_pub_.publish(
        cv_bridge::CvImage(image->header, enc::MONO8, result_.segmentation.labels).toImageMsg());
  }
  if (color_pub_.getNumSubscribers() > 0) {
    color_pub_.publish(cv_bridge::CvImage(image->header, enc::BGR8,
                                          overlayLabels(result_.image8, result_.segmentation.labels,
                                                        overlay_alpha_))
                           .toImageMsg());
  }
  if (confidence_pub_.getNumSubscribers() > 0) {
    cv::Mat confidence8;
    result_.segmentation.confidence.convertTo(confidence8, CV_8U, 255.0);
    confidence_pub_.publish(
        cv_bridge::CvImage(image->header, enc::MONO8, confidence8).toImageMsg());
  }
}

}  // namespace ir_terrain::ros_io

PLUGINLIB_EXPORT_CLASS(ir_terrain::ros_io::TerrainNodelet, nodelet::Nodelet)
