"""Decoding the per-robot mirror with the official protobuf runtime, from nothing but the schema
record the log carries: what Foxglove does with a `protobuf` channel."""

from google.protobuf import descriptor_pb2, descriptor_pool, json_format, message_factory


def message_class(title: str, data: bytes):
    """The message class of `title` from a FileDescriptorSet (a schema record's data)."""
    pool = descriptor_pool.DescriptorPool()
    for file in descriptor_pb2.FileDescriptorSet.FromString(data).file:
        pool.Add(file)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(title))


def decode(title: str, data: bytes, message: bytes) -> dict:
    """A message as a dict of its fields (defaults included, names as declared)."""
    return json_format.MessageToDict(
        message_class(title, data).FromString(message),
        always_print_fields_with_no_presence=True,
        preserving_proto_field_name=True,
    )
