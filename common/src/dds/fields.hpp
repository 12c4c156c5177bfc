// SPDX-License-Identifier: MIT
// Field lists of every topic type, shared by both adapters: each adapter turns
// a list into its plain <-> wire conversion, so a type's fields are listed once.
// The names are those of idl/lpzdds.idl (and of the plain types in lpz/topics.hpp).
#pragma once

#include "lpz/topic_types.hpp"  // LPZ_ALL_TOPIC_TYPES: every topic type

#define LPZ_FIELDS_RobotDescription(F) \
  F(robot_id) F(kind) F(sim_id) F(world) F(sensor_names) F(motor_names) F(step_size) F(control_interval) F(lockstep) F(pose_interval)
#define LPZ_FIELDS_SensorFrame(F) F(robot_id) F(step) F(sim_time) F(values) F(incarnation)
#define LPZ_FIELDS_RobotPose(F) \
  F(robot_id) F(step) F(sim_time) F(position) F(orientation) F(linear_velocity) F(angular_velocity) F(incarnation)
#define LPZ_FIELDS_MotorFrame(F) F(robot_id) F(agent_id) F(step) F(values) F(incarnation)
#define LPZ_FIELDS_InternalsDescription(F) F(agent_id) F(robot_id) F(controller) F(names) F(interval)
#define LPZ_FIELDS_InternalsFrame(F) F(agent_id) F(step) F(sim_time) F(values) F(incarnation)
#define LPZ_FIELDS_Parameter(F) F(name) F(value) F(min_value) F(max_value) F(help)
#define LPZ_FIELDS_ParameterState(F) F(owner_id) F(step) F(parameters)
#define LPZ_FIELDS_ParameterRequest(F) \
  F(target_id) F(requester_id) F(request_seq) F(op) F(name) F(value) F(path)
#define LPZ_FIELDS_ParameterReply(F) \
  F(target_id) F(requester_id) F(request_seq) F(ok) F(message) F(parameters)
#define LPZ_FIELDS_ParameterChange(F) \
  F(owner_id) F(step) F(sim_time) F(name) F(old_value) F(new_value) F(changed_by)
#define LPZ_FIELDS_SimCommand(F) F(sim_id) F(sender_id) F(seq) F(kind) F(value)
#define LPZ_FIELDS_NodeStatus(F) \
  F(node_id) F(role) F(state) F(vendor) F(host) F(pid) F(version) F(robot_id) F(step) F(rate_hz) F(detail) \
      F(ready_for) F(ready_drivers) F(joined_robots) F(joined_loggers)
#define LPZ_FIELDS_AttachRequest(F) F(agent_id) F(robot_id) F(robot_kind) F(take_over) F(detach)
#define LPZ_FIELDS_DriveStatus(F) \
  F(robot_id) F(agent_id) F(sim_id) F(state) F(step) F(message) F(refused_agent) F(refusal) F(incarnation) \
      F(history)
#define LPZ_FIELDS_DriveChange(F) F(agent_id) F(state) F(step)
#define LPZ_FIELDS_RecordProgress(F) F(logger_id) F(robot_id) F(step) F(incarnation) F(logger_incarnation) F(joining)
#define LPZ_FIELDS_Event(F) F(source_id) F(step) F(sim_time) F(kind) F(text) F(about) F(incarnation)
#define LPZ_FIELDS_BodyShape(F) F(name) F(shape) F(size) F(color) F(body) F(position) F(orientation)
#define LPZ_FIELDS_RaySensor(F) F(channel) F(body) F(origin) F(direction) F(range)
#define LPZ_FIELDS_RobotGeometry(F) F(robot_id) F(sim_id) F(world) F(body_count) F(shapes) F(rays)
#define LPZ_FIELDS_WorldGeometry(F)                                                                     \
  F(sim_id) F(world) F(body_count) F(shapes) F(terrain_columns) F(terrain_rows) F(terrain_size) \
      F(terrain_position) F(terrain_color) F(terrain_heights)
#define LPZ_FIELDS_BodyPoses(F) F(owner_id) F(step) F(sim_time) F(poses) F(incarnation)

// The key fields of every topic type (@key in the IDL): what makes an instance,
// for keep-last histories of in-process delivery.
#define LPZ_KEYS_RobotDescription(F) F(robot_id)
#define LPZ_KEYS_SensorFrame(F) F(robot_id)
#define LPZ_KEYS_RobotPose(F) F(robot_id)
#define LPZ_KEYS_MotorFrame(F) F(robot_id)
#define LPZ_KEYS_InternalsDescription(F) F(agent_id)
#define LPZ_KEYS_InternalsFrame(F) F(agent_id)
#define LPZ_KEYS_ParameterState(F) F(owner_id)
#define LPZ_KEYS_ParameterRequest(F) F(target_id)
#define LPZ_KEYS_ParameterReply(F) F(target_id)
#define LPZ_KEYS_ParameterChange(F) F(owner_id)
#define LPZ_KEYS_SimCommand(F) F(sim_id)
#define LPZ_KEYS_NodeStatus(F) F(node_id)
#define LPZ_KEYS_AttachRequest(F) F(agent_id)
#define LPZ_KEYS_DriveStatus(F) F(robot_id)
#define LPZ_KEYS_RecordProgress(F) F(logger_id) F(robot_id)
#define LPZ_KEYS_Event(F) F(source_id)
#define LPZ_KEYS_RobotGeometry(F) F(robot_id)
#define LPZ_KEYS_WorldGeometry(F) F(sim_id) F(world)
#define LPZ_KEYS_BodyPoses(F) F(owner_id)

// The other bounded-string (Id) fields: in-process delivery checks their length
// as the wire would.
#define LPZ_IDS_RobotDescription(F)
#define LPZ_IDS_SensorFrame(F)
#define LPZ_IDS_RobotPose(F)
#define LPZ_IDS_MotorFrame(F) F(agent_id)
#define LPZ_IDS_InternalsDescription(F) F(robot_id)
#define LPZ_IDS_InternalsFrame(F)
#define LPZ_IDS_ParameterState(F)
#define LPZ_IDS_ParameterRequest(F) F(requester_id)
#define LPZ_IDS_ParameterReply(F) F(requester_id)
#define LPZ_IDS_ParameterChange(F) F(changed_by)
#define LPZ_IDS_SimCommand(F) F(sender_id)
#define LPZ_IDS_NodeStatus(F)
#define LPZ_IDS_AttachRequest(F) F(robot_id)
#define LPZ_IDS_DriveStatus(F) F(agent_id) F(sim_id)
#define LPZ_IDS_RecordProgress(F)
#define LPZ_IDS_Event(F)
#define LPZ_IDS_RobotGeometry(F) F(sim_id)
#define LPZ_IDS_WorldGeometry(F)
#define LPZ_IDS_BodyPoses(F)
