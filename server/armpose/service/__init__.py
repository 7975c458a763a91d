"""The gRPC service (armpose.v1.ArmPose) around the core: conversion, status mapping,
servicer and server factory. The core never imports this package."""

from armpose.service.server import SERVICE_NAME, create_server, stop
from armpose.service.servicer import ArmPoseServicer, ServiceLimits

__all__ = ["ArmPoseServicer", "SERVICE_NAME", "ServiceLimits", "create_server", "stop"]
