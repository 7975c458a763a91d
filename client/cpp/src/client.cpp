#include "armpose/client.h"

#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/wire_format_lite.h>

#include <utility>

namespace armpose {
namespace {

using google::protobuf::io::CodedInputStream;
using google::protobuf::internal::WireFormatLite;

// Reads a length-delimited field's bytes; false on malformed input.
bool ReadBytes(CodedInputStream* in, std::string* out) {
  uint32_t len = 0;
  return in->ReadVarint32(&len) && in->ReadString(out, static_cast<int>(len));
}

// Iterates the top-level fields of `bytes`, calling on_bytes(field, value) for
// length-delimited ones and skipping the others. False on malformed input.
template <typename F>
bool ForEachBytesField(const std::string& bytes, F on_bytes) {
  CodedInputStream in(reinterpret_cast<const uint8_t*>(bytes.data()), static_cast<int>(bytes.size()));
  while (true) {
    const uint32_t tag = in.ReadTag();
    if (tag == 0) return true;
    const int field = WireFormatLite::GetTagFieldNumber(tag);
    if (WireFormatLite::GetTagWireType(tag) == WireFormatLite::WIRETYPE_LENGTH_DELIMITED) {
      std::string value;
      if (!ReadBytes(&in, &value)) return false;
      on_bytes(field, value);
    } else if (!WireFormatLite::SkipField(&in, tag)) {
      return false;
    }
  }
}

}  // namespace

std::string StatusCodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return "OK";
    case grpc::StatusCode::CANCELLED: return "CANCELLED";
    case grpc::StatusCode::UNKNOWN: return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT: return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED: return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND: return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS: return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED: return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION: return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED: return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE: return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED: return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL: return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE: return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS: return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED: return "UNAUTHENTICATED";
    default: return "CODE_" + std::to_string(static_cast<int>(code));
  }
}

std::vector<FieldViolation> ParseFieldViolations(const std::string& status_details) {
  // google.rpc.Status { int32 code = 1; string message = 2; repeated google.protobuf.Any details = 3; }
  // google.protobuf.Any { string type_url = 1; bytes value = 2; }
  // google.rpc.BadRequest { repeated FieldViolation field_violations = 1; }
  // FieldViolation { string field = 1; string description = 2; }
  std::vector<FieldViolation> out;
  ForEachBytesField(status_details, [&](int field, const std::string& any) {
    if (field != 3) return;
    std::string type_url, value;
    ForEachBytesField(any, [&](int f, const std::string& v) {
      if (f == 1) type_url = v;
      if (f == 2) value = v;
    });
    if (type_url.size() < 21 || type_url.compare(type_url.size() - 21, 21, "google.rpc.BadRequest") != 0) return;
    ForEachBytesField(value, [&](int f, const std::string& violation) {
      if (f != 1) return;
      FieldViolation fv;
      ForEachBytesField(violation, [&](int g, const std::string& v) {
        if (g == 1) fv.field = v;
        if (g == 2) fv.description = v;
      });
      out.push_back(std::move(fv));
    });
  });
  return out;
}

RpcError::RpcError(const std::string& method, const grpc::Status& status)
    : std::runtime_error("armpose " + method + ": " + StatusCodeName(status.error_code()) + ": " +
                         status.error_message()),
      code_(status.error_code()),
      message_(status.error_message()),
      violations_(ParseFieldViolations(status.error_details())) {}

std::string RpcError::code_name() const { return StatusCodeName(code_); }

// ---------------------------------------------------------------------------- Tracker
Tracker::Tracker(std::unique_ptr<grpc::ClientContext> context,
                 std::unique_ptr<grpc::ClientReaderWriter<pb::TrackSequenceRequest, pb::TrackSequenceResponse>> stream)
    : context_(std::move(context)), stream_(std::move(stream)) {}

Tracker::~Tracker() {
  if (!finished_) {
    context_->TryCancel();
    stream_->Finish();
  }
}

void Tracker::Send(const pb::FrameArrays& frames) {
  pb::TrackSequenceRequest req;
  *req.mutable_frames() = frames;
  if (closed_ || !stream_->Write(req)) {
    throw std::runtime_error("armpose TrackSequence: stream closed (call Finish() for the status)");
  }
}

bool Tracker::Read(pb::TrackSequenceResponse* response) { return stream_->Read(response); }

void Tracker::CloseSend() {
  if (!closed_) {
    stream_->WritesDone();
    closed_ = true;
  }
}

void Tracker::Finish() {
  CloseSend();
  pb::TrackSequenceResponse drain;
  while (stream_->Read(&drain)) {
  }
  const grpc::Status status = stream_->Finish();
  finished_ = true;
  if (!status.ok()) throw RpcError("TrackSequence", status);
}

// ---------------------------------------------------------------------------- Client
Client::Client(const std::string& target, ClientOptions options) : options_(std::move(options)) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options_.max_receive_message_bytes);
  args.SetMaxSendMessageSize(options_.max_receive_message_bytes);
  auto creds = options_.credentials ? options_.credentials : grpc::InsecureChannelCredentials();
  channel_ = grpc::CreateCustomChannel(target, creds, args);
  stub_ = pb::ArmPose::NewStub(channel_);
  scene_stub_ = pb::ArmPoseScene::NewStub(channel_);
}

Client::Client(std::shared_ptr<grpc::Channel> channel, ClientOptions options)
    : channel_(std::move(channel)),
      stub_(pb::ArmPose::NewStub(channel_)),
      scene_stub_(pb::ArmPoseScene::NewStub(channel_)),
      options_(std::move(options)) {}

bool Client::WaitForConnected(std::chrono::milliseconds timeout) {
  return channel_->WaitForConnected(std::chrono::system_clock::now() + timeout);
}

std::unique_ptr<grpc::ClientContext> Client::NewContext() const {
  auto ctx = std::make_unique<grpc::ClientContext>();
  if (options_.timeout.count() > 0) ctx->set_deadline(std::chrono::system_clock::now() + options_.timeout);
  if (!options_.token.empty()) ctx->AddMetadata("authorization", "Bearer " + options_.token);
  return ctx;
}

#define ARMPOSE_UNARY(METHOD, REQUEST, RESPONSE)                 \
  RESPONSE Client::METHOD(const REQUEST& request) {              \
    auto ctx = NewContext();                                     \
    RESPONSE response;                                           \
    grpc::Status status = stub_->METHOD(ctx.get(), request, &response); \
    if (!status.ok()) throw RpcError(#METHOD, status);           \
    return response;                                             \
  }

ARMPOSE_UNARY(SolveFrame, pb::SolveFrameRequest, pb::SolveFrameResponse)
ARMPOSE_UNARY(SolveBatch, pb::SolveBatchRequest, pb::SolveBatchResponse)
ARMPOSE_UNARY(CheckMotion, pb::CheckMotionRequest, pb::CheckMotionResponse)
ARMPOSE_UNARY(ForwardKinematics, pb::ForwardKinematicsRequest, pb::ForwardKinematicsResponse)
ARMPOSE_UNARY(Jacobian, pb::JacobianRequest, pb::JacobianResponse)
#undef ARMPOSE_UNARY

pb::TrackBodyResponse Client::TrackBody(const pb::TrackBodyRequest& request) {
  auto ctx = NewContext();
  pb::TrackBodyResponse response;
  grpc::Status status = scene_stub_->TrackBody(ctx.get(), request, &response);
  if (!status.ok()) throw RpcError("TrackBody", status);
  return response;
}

pb::ArmModel Client::GetModel() {
  auto ctx = NewContext();
  pb::GetModelResponse response;
  grpc::Status status = stub_->GetModel(ctx.get(), pb::GetModelRequest(), &response);
  if (!status.ok()) throw RpcError("GetModel", status);
  return response.model();
}

std::unique_ptr<Tracker> Client::Track(const pb::TrackConfig& config) {
  auto ctx = NewContext();
  auto stream = stub_->TrackSequence(ctx.get());
  pb::TrackSequenceRequest first;
  *first.mutable_config() = config;
  // A failed first write shows up as the stream's status in Finish().
  stream->Write(first);
  return std::make_unique<Tracker>(std::move(ctx), std::move(stream));
}

std::vector<pb::TrackSequenceResponse> Client::TrackAll(const pb::TrackConfig& config,
                                                        const std::vector<pb::FrameArrays>& chunks) {
  auto tracker = Track(config);
  std::thread writer([&] {
    try {
      for (const auto& chunk : chunks) tracker->Send(chunk);
    } catch (const std::runtime_error&) {
      // the stream broke: Finish() below reports why
    }
    tracker->CloseSend();
  });
  std::vector<pb::TrackSequenceResponse> out;
  pb::TrackSequenceResponse response;
  while (tracker->Read(&response)) out.push_back(response);
  writer.join();
  tracker->Finish();
  return out;
}

}  // namespace armpose
