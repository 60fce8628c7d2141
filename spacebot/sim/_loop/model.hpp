// The Pinocchio model of a ModelSpec (spacebot.sim.engine.model_spec), and what every part of the loop shares:
// the joint collection the models are built over, the index and reference types, np.clip.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <pinocchio/multibody.hpp>

#include "spec.hpp"

namespace spacebot
{
#ifndef SPACEBOT_DEFAULT_JOINT_COLLECTION
  /// The joints a SpaceRobot can have: a free-flyer or planar root and single-DoF revolute joints
  /// (plus the mimic joint, which Pinocchio's model code names). A narrower variant than
  /// Pinocchio's default collection: the algorithms are the same templates, instantiated over
  /// 7 joint types instead of 25, which builds about three times faster and dispatches faster.
  template<typename _Scalar, int _Options>
  struct JointCollectionTpl
  {
    typedef _Scalar Scalar;
    static constexpr int Options = _Options;

    typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 0> JointModelRX;
    typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
    typedef pinocchio::JointModelRevoluteTpl<Scalar, Options, 2> JointModelRZ;
    typedef pinocchio::JointModelRevoluteUnalignedTpl<Scalar, Options> JointModelRevoluteUnaligned;
    typedef pinocchio::JointModelFreeFlyerTpl<Scalar, Options> JointModelFreeFlyer;
    typedef pinocchio::JointModelPlanarTpl<Scalar, Options> JointModelPlanar;
    typedef pinocchio::JointModelMimicTpl<Scalar, Options, JointCollectionTpl> JointModelMimic;
    typedef boost::variant<
      JointModelRX,
      JointModelRY,
      JointModelRZ,
      JointModelFreeFlyer,
      JointModelPlanar,
      JointModelRevoluteUnaligned,
      boost::recursive_wrapper<JointModelMimic>>
      JointModelVariant;

    typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 0> JointDataRX;
    typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 1> JointDataRY;
    typedef pinocchio::JointDataRevoluteTpl<Scalar, Options, 2> JointDataRZ;
    typedef pinocchio::JointDataRevoluteUnalignedTpl<Scalar, Options> JointDataRevoluteUnaligned;
    typedef pinocchio::JointDataFreeFlyerTpl<Scalar, Options> JointDataFreeFlyer;
    typedef pinocchio::JointDataPlanarTpl<Scalar, Options> JointDataPlanar;
    typedef pinocchio::JointDataMimicTpl<Scalar, Options, JointCollectionTpl> JointDataMimic;
    typedef boost::variant<
      JointDataRX,
      JointDataRY,
      JointDataRZ,
      JointDataFreeFlyer,
      JointDataPlanar,
      JointDataRevoluteUnaligned,
      boost::recursive_wrapper<JointDataMimic>>
      JointDataVariant;
  };
  using Model = pinocchio::ModelTpl<double, 0, JointCollectionTpl>;
  using Data = pinocchio::DataTpl<double, 0, JointCollectionTpl>;
  using JointModel = pinocchio::JointModelTpl<double, 0, JointCollectionTpl>;
#else
  using Model = pinocchio::Model;
  using Data = pinocchio::Data;
  using JointModel = pinocchio::JointModel;
#endif

  using Indices = std::vector<Index>;
  using ConstMatRef = Eigen::Ref<const Mat>;
  using ConstVecRef = Eigen::Ref<const Vec>;

  inline pinocchio::SE3 placement(const double * p)
  {
    // 12 numbers: the rotation row by row, then the translation
    Eigen::Matrix3d R;
    R << p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8];
    return pinocchio::SE3(R, Eigen::Vector3d(p[9], p[10], p[11]));
  }

  inline pinocchio::SE3 placement_row(const Mat & rows, Index i)
  {
    double p[12];
    for (int j = 0; j < 12; ++j)
      p[j] = rows(i, j);
    return placement(p);
  }

  /// The Pinocchio model of a ModelSpec (spacebot.sim.engine.model_spec), with its end-point frame.
  inline std::pair<Model, pinocchio::FrameIndex> build_model(const ModelSpec & spec, const std::string & field)
  {
    const Index nj = Index(spec.joint_type.size());
    expect_size(field + ".joint_parent", Index(spec.joint_parent.size()), nj);
    expect_shape(field + ".joint_placement", spec.joint_placement, nj, 12);
    expect_shape(field + ".joint_axis", spec.joint_axis, nj, 3);
    expect_shape(field + ".inertia", spec.inertia, nj, 13);
    expect_size(field + ".frame_placement", spec.frame_placement.size(), 12);
    Model model;
    for (Index i = 0; i < nj; ++i)
    {
      JointModel joint;
      switch (spec.joint_type[size_t(i)])
      {
      case JointType::free_flyer:
        joint = pinocchio::JointModelFreeFlyer();
        break;
      case JointType::planar:
        joint = pinocchio::JointModelPlanar();
        break;
      case JointType::rx:
        joint = pinocchio::JointModelRX();
        break;
      case JointType::ry:
        joint = pinocchio::JointModelRY();
        break;
      case JointType::rz:
        joint = pinocchio::JointModelRZ();
        break;
      case JointType::revolute_unaligned:
        joint = pinocchio::JointModelRevoluteUnaligned(Eigen::Vector3d(spec.joint_axis.row(i).transpose()));
        break;
      default:
        throw SpecError(field + ".joint_type: no joint type " + std::to_string(int(spec.joint_type[size_t(i)])));
      }
      const long parent = spec.joint_parent[size_t(i)];
      if (parent < 0 || parent > i)
        throw SpecError(field + ".joint_parent: joint " + std::to_string(i + 1) + " has parent " + std::to_string(parent));
      const auto jid = model.addJoint(
        pinocchio::JointIndex(parent), joint, placement_row(spec.joint_placement, i), "joint" + std::to_string(i + 1));
      const auto in = spec.inertia.row(i);
      Eigen::Matrix3d I;
      I << in[4], in[5], in[6], in[7], in[8], in[9], in[10], in[11], in[12];
      // set, not appendBodyToJoint: adding to a zero inertia would round the lever
      model.inertias[jid] = pinocchio::Inertia(in[0], Eigen::Vector3d(in[1], in[2], in[3]), I);
    }
    expect_size(field + ".armature", spec.armature.size(), model.nv);
    model.armature = spec.armature;
    model.gravity.setZero();
    if (spec.frame_parent < 0 || spec.frame_parent > nj)
      throw SpecError(field + ".frame_parent: no joint " + std::to_string(spec.frame_parent));
    const auto fid = model.addFrame(Model::Frame(
      "end_point", pinocchio::JointIndex(spec.frame_parent), 0, placement(spec.frame_placement.data()),
      pinocchio::OP_FRAME));
    return {model, fid};
  }

  /// Operational frames added to the model, one per row of (parents, placements: 12 numbers, rotation row by row
  /// then translation), named field_frame0, field_frame1, ...; their ids. The joints' inertias are left as they
  /// are (addFrame would add the frames' zero inertia, which rounds the lever).
  inline std::vector<pinocchio::FrameIndex>
  add_frames(Model & model, const Ints & parents, const Mat & placements, const std::string & field)
  {
    expect_shape(field + ".frame_placement", placements, Index(parents.size()), 12);
    std::vector<pinocchio::FrameIndex> ids;
    for (size_t i = 0; i < parents.size(); ++i)
    {
      if (parents[i] < 0 || parents[i] >= long(model.njoints))
        throw SpecError(field + ".frame_parent: no joint " + std::to_string(parents[i]));
      ids.push_back(model.addFrame(Model::Frame(
        field + "_frame" + std::to_string(i), pinocchio::JointIndex(parents[i]), 0,
        placement_row(placements, Index(i)), pinocchio::OP_FRAME),
        false));
    }
    return ids;
  }

  inline double clip(double x, double lo, double hi)
  {
    // np.clip: NaN passes through
    return x < lo ? lo : (x > hi ? hi : x);
  }
} // namespace spacebot
