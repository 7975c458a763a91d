// armpose::Client: a thin C++ wrapper over the armpose.v1.ArmPose gRPC service.
//
// Example:
//   armpose::Client client("127.0.0.1:50051");
//   armpose::pb::SolveFrameRequest req;            // camera, shoulder, elbow, wrist...
//   armpose::pb::SolveFrameResponse res = client.SolveFrame(req);
//   const armpose::pb::Candidate& best = res.candidates(0);   // best first
//
// Every call throws armpose::RpcError (with the gRPC status code and the BadRequest
// field violations the server sent) when the call fails. Units are the proto's:
// metres, radians, seconds, pixels.
#pragma once

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <grpcpp/grpcpp.h>

#include "armpose/arrays.h"
#include "armpose/v1/armpose_service.grpc.pb.h"
#include "armpose/v1/armpose_service.pb.h"
#include "armpose/v1/scene_service.grpc.pb.h"
#include "armpose/v1/scene_service.pb.h"

namespace armpose {

// One google.rpc.BadRequest.FieldViolation from the error details.
struct FieldViolation {
  std::string field;        // request field path, e.g. "elbow.u_px"
  std::string description;  // one-line reason
};

// A failed call: the gRPC status and, when the server attached a google.rpc.Status
// with a BadRequest detail, its field violations.
class RpcError : public std::runtime_error {
 public:
  RpcError(const std::string& method, const grpc::Status& status);

  grpc::StatusCode code() const { return code_; }
  // The status code's canonical name, e.g. "INVALID_ARGUMENT".
  std::string code_name() const;
  const std::string& message() const { return message_; }
  const std::vector<FieldViolation>& violations() const { return violations_; }
  // The first violation's field, or "" when there is none.
  std::string field() const { return violations_.empty() ? std::string() : violations_.front().field; }

 private:
  grpc::StatusCode code_;
  std::string message_;
  std::vector<FieldViolation> violations_;
};

// Canonical name of a gRPC status code ("OK", "INVALID_ARGUMENT", ...).
std::string StatusCodeName(grpc::StatusCode code);

// Decodes the field violations of a serialized google.rpc.Status (grpc::Status::error_details()).
std::vector<FieldViolation> ParseFieldViolations(const std::string& status_details);

struct ClientOptions {
  // Per-call deadline; zero = none.
  std::chrono::milliseconds timeout{std::chrono::seconds(30)};
  // Channel credentials; null = insecure (plain TCP, e.g. 127.0.0.1). For TLS and
  // mutual TLS: armpose::TlsCredentials (armpose/credentials.h).
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  // Bearer token sent as "authorization: Bearer <token>" on every call (servers run with
  // --token-file); empty = none. Over plaintext it travels in the clear: use TLS.
  std::string token;
  // Largest message accepted from the server [bytes] (large SolveBatch answers).
  int max_receive_message_bytes = 64 * 1024 * 1024;
};

// A TrackSequence stream: one tracking session. Send the config (done by
// Client::Track), then chunks of frames; read result messages in order.
class Tracker {
 public:
  Tracker(std::unique_ptr<grpc::ClientContext> context,
          std::unique_ptr<grpc::ClientReaderWriter<pb::TrackSequenceRequest, pb::TrackSequenceResponse>> stream);
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // Sends a chunk of consecutive frames (frames.timestamps_s required). Throws on a
  // broken stream (the error is then reported by Finish()).
  void Send(const pb::FrameArrays& frames);
  // Reads the next result message; false once the server has ended the stream.
  bool Read(pb::TrackSequenceResponse* response);
  // Half-closes the stream (no more chunks); results keep coming until Read is false.
  void CloseSend();
  // Waits for the end of the stream; throws RpcError unless it ended with OK.
  void Finish();

 private:
  std::unique_ptr<grpc::ClientContext> context_;
  std::unique_ptr<grpc::ClientReaderWriter<pb::TrackSequenceRequest, pb::TrackSequenceResponse>> stream_;
  bool closed_ = false;
  bool finished_ = false;
};

class Client {
 public:
  // Connects (lazily) to `target`, e.g. "127.0.0.1:50051".
  explicit Client(const std::string& target, ClientOptions options = {});
  // Uses an existing channel.
  explicit Client(std::shared_ptr<grpc::Channel> channel, ClientOptions options = {});

  // Blocks until the channel is connected or `timeout` passes; true when connected.
  bool WaitForConnected(std::chrono::milliseconds timeout);

  // The arm model: DH table, lengths, limits, comfort posture, URDF text.
  pb::ArmModel GetModel();
  // One frame: status and candidates, best first. A bad field throws INVALID_ARGUMENT.
  pb::SolveFrameResponse SolveFrame(const pb::SolveFrameRequest& request);
  // N frames as packed arrays; bad frames come back in response.errors().
  pb::SolveBatchResponse SolveBatch(const pb::SolveBatchRequest& request);
  // Opens a tracking session and sends `config` as its first message.
  std::unique_ptr<Tracker> Track(const pb::TrackConfig& config);
  // Convenience: one whole session. Sends every chunk (from a writer thread, so large
  // sessions do not stall on flow control), half-closes and returns every response.
  std::vector<pb::TrackSequenceResponse> TrackAll(const pb::TrackConfig& config,
                                                  const std::vector<pb::FrameArrays>& chunks);
  // Joint velocities/accelerations and limit violations of a trajectory.
  pb::CheckMotionResponse CheckMotion(const pb::CheckMotionRequest& request);
  // Elbow and wrist in the torso frame for q.
  pb::ForwardKinematicsResponse ForwardKinematics(const pb::ForwardKinematicsRequest& request);
  // 6x4 stacked linear Jacobian of elbow and wrist for q.
  pb::JacobianResponse Jacobian(const pb::JacobianRequest& request);
  // Whole-body keypoints of one person over N frames (+ hints): the server estimates
  // the scene and answers both arms' postures (armpose.v1.ArmPoseScene, docs/TRACK.md).
  pb::TrackBodyResponse TrackBody(const pb::TrackBodyRequest& request);

  pb::ArmPose::Stub& stub() { return *stub_; }

 private:
  std::unique_ptr<grpc::ClientContext> NewContext() const;

  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<pb::ArmPose::Stub> stub_;
  std::unique_ptr<pb::ArmPoseScene::Stub> scene_stub_;
  ClientOptions options_;
};

}  // namespace armpose
