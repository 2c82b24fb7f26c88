#include "backend_vulkan/vulkan_renderer.hpp"

#include <algorithm>
#include <cstring>

#include "backend_vulkan/check.hpp"
#include "core/error.hpp"
#include "core/format.hpp"
#include "core/view.hpp"

namespace sph::vulkan {

namespace {

// A single draw or read-back that does not finish in this long means a hung device.
constexpr double kDrawTimeoutSeconds = 60.0;

// The settings a recorded frame bakes into its commands (the rest lives in the uniform block).
bool same_commands(const DrawSettings& a, const DrawSettings& b) {
  return a.width == b.width && a.height == b.height && a.field == b.field && a.round_points == b.round_points &&
         a.box_outline == b.box_outline && std::equal(a.background, a.background + 4, b.background);
}

}  // namespace

Renderer::Renderer(Device& d) : device(d) {
  max_point_size = d.features().largePoints ? d.limits().pointSizeRange[1] : 1.0f;

  // A depth format every implementation has for depth attachments (one of the two is required).
  for (VkFormat f : {VK_FORMAT_D32_SFLOAT, VK_FORMAT_X8_D24_UNORM_PACK32, VK_FORMAT_D24_UNORM_S8_UINT}) {
    VkFormatProperties props;
    vkGetPhysicalDeviceFormatProperties(d.physical(), f, &props);
    if (props.optimalTilingFeatures & VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT) {
      depth_format = f;
      break;
    }
  }
  if (depth_format == VK_FORMAT_UNDEFINED) throw Unsupported("this Vulkan device offers no depth attachment format");

  // One render pass for every target. The colour image is cleared, drawn and left ready to be
  // copied (read_image) or blitted (the viewer). The external dependencies order a frame after
  // the previous frame's colour and depth writes and after the copy or blit that read it (WAR),
  // and the copy or blit after this frame's writes.
  VkAttachmentDescription attachments[2]{};
  attachments[0].format = kColorFormat;
  attachments[0].samples = VK_SAMPLE_COUNT_1_BIT;
  attachments[0].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  attachments[0].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  attachments[0].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  attachments[0].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  attachments[0].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  attachments[0].finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
  attachments[1].format = depth_format;
  attachments[1].samples = VK_SAMPLE_COUNT_1_BIT;
  attachments[1].loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
  attachments[1].storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  attachments[1].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  attachments[1].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  attachments[1].initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  attachments[1].finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
  const VkAttachmentReference color_ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  const VkAttachmentReference depth_ref{1, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
  VkSubpassDescription subpass{};
  subpass.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  subpass.colorAttachmentCount = 1;
  subpass.pColorAttachments = &color_ref;
  subpass.pDepthStencilAttachment = &depth_ref;
  constexpr VkPipelineStageFlags kTests =
      VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
  VkSubpassDependency dependencies[2]{};
  dependencies[0].srcSubpass = VK_SUBPASS_EXTERNAL;
  dependencies[0].dstSubpass = 0;
  dependencies[0].srcStageMask =
      VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT | kTests;
  dependencies[0].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
  dependencies[0].dstStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | kTests;
  dependencies[0].dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT |
                                  VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT |
                                  VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
  dependencies[1].srcSubpass = 0;
  dependencies[1].dstSubpass = VK_SUBPASS_EXTERNAL;
  dependencies[1].srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  dependencies[1].srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  dependencies[1].dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
  dependencies[1].dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
  VkRenderPassCreateInfo rp{};
  rp.sType = VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO;
  rp.attachmentCount = 2;
  rp.pAttachments = attachments;
  rp.subpassCount = 1;
  rp.pSubpasses = &subpass;
  rp.dependencyCount = 2;
  rp.pDependencies = dependencies;
  VkRenderPass pass = VK_NULL_HANDLE;
  check(vkCreateRenderPass(device.get(), &rp, nullptr, &pass), "vkCreateRenderPass", "the particle draw");
  render_pass = RenderPass(device.get(), pass);
  device.name(VK_OBJECT_TYPE_RENDER_PASS, pass, "particles");

  // The draw's own descriptor set: its parameter block, read by the vertex shader.
  const VkDescriptorSetLayoutBinding binding{draw::kDrawParamsBinding, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1,
                                             VK_SHADER_STAGE_VERTEX_BIT, nullptr};
  VkDescriptorSetLayoutCreateInfo layout_info{};
  layout_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
  layout_info.bindingCount = 1;
  layout_info.pBindings = &binding;
  VkDescriptorSetLayout set_layout_raw = VK_NULL_HANDLE;
  check(vkCreateDescriptorSetLayout(device.get(), &layout_info, nullptr, &set_layout_raw), "vkCreateDescriptorSetLayout",
        "the particle draw");
  set_layout = DescriptorSetLayout(device.get(), set_layout_raw);
  VkPipelineLayoutCreateInfo pl{};
  pl.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  pl.setLayoutCount = 1;
  pl.pSetLayouts = &set_layout_raw;
  VkPipelineLayout pl_raw = VK_NULL_HANDLE;
  check(vkCreatePipelineLayout(device.get(), &pl, nullptr, &pl_raw), "vkCreatePipelineLayout", "the particle draw");
  pipeline_layout = PipelineLayout(device.get(), pl_raw);

  const VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, static_cast<std::uint32_t>(kUniformSlots)};
  VkDescriptorPoolCreateInfo pool_info{};
  pool_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
  pool_info.maxSets = static_cast<std::uint32_t>(kUniformSlots);
  pool_info.poolSizeCount = 1;
  pool_info.pPoolSizes = &size;
  VkDescriptorPool pool_raw = VK_NULL_HANDLE;
  check(vkCreateDescriptorPool(device.get(), &pool_info, nullptr, &pool_raw), "vkCreateDescriptorPool", "the particle draw");
  descriptor_pool = DescriptorPool(device.get(), pool_raw);
  for (std::size_t s = 0; s < kUniformSlots; ++s) {
    uniforms[s] = d.create_buffer(sizeof(draw::DrawParams), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, kUploadMemory,
                                  "draw parameter block");
    device.name(VK_OBJECT_TYPE_BUFFER, uniforms[s].buffer.get(), cat("draw params ", s));
    VkDescriptorSetAllocateInfo set_info{};
    set_info.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    set_info.descriptorPool = pool_raw;
    set_info.descriptorSetCount = 1;
    set_info.pSetLayouts = &set_layout_raw;
    check(vkAllocateDescriptorSets(device.get(), &set_info, &sets[s]), "vkAllocateDescriptorSets", "the particle draw");
    const VkDescriptorBufferInfo buffer_info{uniforms[s].buffer.get(), 0, sizeof(draw::DrawParams)};
    VkWriteDescriptorSet w{};
    w.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    w.dstSet = sets[s];
    w.dstBinding = draw::kDrawParamsBinding;
    w.descriptorCount = 1;
    w.descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER;
    w.pBufferInfo = &buffer_info;
    vkUpdateDescriptorSets(device.get(), 1, &w, 0, nullptr);
  }

  vertex_module = d.create_shader_module(draw::vertex_spirv(), "particles.vert");
  fragment_module = d.create_shader_module(draw::fragment_spirv(), "particles.frag");
  device.name(VK_OBJECT_TYPE_SHADER_MODULE, vertex_module.get(), "particles.vert");
  device.name(VK_OBJECT_TYPE_SHADER_MODULE, fragment_module.get(), "particles.frag");
}

void Renderer::check_settings(const DrawSettings& s) const {
  draw::check_settings(s, std::min(device.limits().maxFramebufferWidth, device.limits().maxFramebufferHeight),
                       max_point_size);
}

VkPipeline Renderer::pipeline(ColorField field, bool round_points) {
  Pipeline& slot = pipelines.at(static_cast<std::size_t>(field)).at(round_points ? 1 : 0);
  if (!slot)
    slot = Pipeline(device.get(), create_pipeline(static_cast<std::uint32_t>(field), round_points, false,
                                            cat("particles coloured by ", to_string(field),
                                                round_points ? ", round" : "")));
  return slot.get();
}

VkPipeline Renderer::create_pipeline(std::uint32_t field_value, bool round_points, bool outline,
                                                     const std::string& what) {
  const VkBool32 round_value = round_points ? VK_TRUE : VK_FALSE;
  const VkSpecializationMapEntry field_entry{draw::kSpecField, 0, 4};
  const VkSpecializationMapEntry round_entry{draw::kSpecRoundPoints, 0, 4};
  const VkSpecializationInfo vertex_spec{1, &field_entry, 4, &field_value};
  const VkSpecializationInfo fragment_spec{1, &round_entry, 4, &round_value};
  VkPipelineShaderStageCreateInfo stages[2]{};
  stages[0].sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
  stages[0].module = vertex_module.get();
  stages[0].pName = "main";
  stages[0].pSpecializationInfo = &vertex_spec;
  stages[1].sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
  stages[1].module = fragment_module.get();
  stages[1].pName = "main";
  stages[1].pSpecializationInfo = &fragment_spec;

  // Particles: two vertex buffers, one attribute each, the simulation's positions and the
  // field's buffer. The outline: one interleaved buffer of positions and colours.
  const draw::FieldSource source =
      draw::field_source(outline ? ColorField::none : static_cast<ColorField>(field_value));
  const VkVertexInputBindingDescription particle_bindings[2] = {
      {draw::kPositionLocation, 16, VK_VERTEX_INPUT_RATE_VERTEX},
      {draw::kFieldLocation, 4 * source.components, VK_VERTEX_INPUT_RATE_VERTEX}};
  const VkVertexInputAttributeDescription particle_attributes[2] = {
      {draw::kPositionLocation, draw::kPositionLocation, VK_FORMAT_R32G32B32A32_SFLOAT, 0},
      {draw::kFieldLocation, draw::kFieldLocation,
       source.components == 4 ? VK_FORMAT_R32G32B32A32_SFLOAT : VK_FORMAT_R32_SFLOAT, 0}};
  const VkVertexInputBindingDescription outline_binding{0, draw::kOutlineStride, VK_VERTEX_INPUT_RATE_VERTEX};
  const VkVertexInputAttributeDescription outline_attributes[2] = {
      {draw::kPositionLocation, 0, VK_FORMAT_R32G32B32A32_SFLOAT, 0},
      {draw::kFieldLocation, 0, VK_FORMAT_R32G32B32A32_SFLOAT, 16}};
  VkPipelineVertexInputStateCreateInfo vertex_input{};
  vertex_input.sType = VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO;
  vertex_input.vertexBindingDescriptionCount = outline ? 1 : 2;
  vertex_input.pVertexBindingDescriptions = outline ? &outline_binding : particle_bindings;
  vertex_input.vertexAttributeDescriptionCount = 2;
  vertex_input.pVertexAttributeDescriptions = outline ? outline_attributes : particle_attributes;
  VkPipelineInputAssemblyStateCreateInfo assembly{};
  assembly.sType = VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO;
  assembly.topology = outline ? VK_PRIMITIVE_TOPOLOGY_LINE_LIST : VK_PRIMITIVE_TOPOLOGY_POINT_LIST;
  VkPipelineViewportStateCreateInfo viewport{};
  viewport.sType = VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO;
  viewport.viewportCount = 1;
  viewport.scissorCount = 1;
  VkPipelineRasterizationStateCreateInfo raster{};
  raster.sType = VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO;
  raster.polygonMode = VK_POLYGON_MODE_FILL;
  raster.cullMode = VK_CULL_MODE_NONE;
  raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
  raster.lineWidth = 1.0f;
  VkPipelineMultisampleStateCreateInfo multisample{};
  multisample.sType = VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO;
  multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  // LESS_OR_EQUAL: in 2D every point has the same depth and the last drawn wins, as with no
  // depth test; in 3D the nearest wins. The same rule as the OpenGL renderer.
  VkPipelineDepthStencilStateCreateInfo depth{};
  depth.sType = VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO;
  depth.depthTestEnable = VK_TRUE;
  depth.depthWriteEnable = VK_TRUE;
  depth.depthCompareOp = VK_COMPARE_OP_LESS_OR_EQUAL;
  VkPipelineColorBlendAttachmentState blend_attachment{};
  blend_attachment.colorWriteMask =
      VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
  VkPipelineColorBlendStateCreateInfo blend{};
  blend.sType = VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO;
  blend.attachmentCount = 1;
  blend.pAttachments = &blend_attachment;
  const VkDynamicState dynamic_states[] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
  VkPipelineDynamicStateCreateInfo dynamic{};
  dynamic.sType = VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO;
  dynamic.dynamicStateCount = 2;
  dynamic.pDynamicStates = dynamic_states;

  VkGraphicsPipelineCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO;
  info.stageCount = 2;
  info.pStages = stages;
  info.pVertexInputState = &vertex_input;
  info.pInputAssemblyState = &assembly;
  info.pViewportState = &viewport;
  info.pRasterizationState = &raster;
  info.pMultisampleState = &multisample;
  info.pDepthStencilState = &depth;
  info.pColorBlendState = &blend;
  info.pDynamicState = &dynamic;
  info.layout = pipeline_layout.get();
  info.renderPass = render_pass.get();
  info.subpass = 0;
  VkPipeline p = VK_NULL_HANDLE;
  check(vkCreateGraphicsPipelines(device.get(), VK_NULL_HANDLE, 1, &info, nullptr, &p), "vkCreateGraphicsPipelines", what);
  device.name(VK_OBJECT_TYPE_PIPELINE, p, what);
  return p;
}

AttachmentImage Renderer::create_attachment(std::uint32_t width, std::uint32_t height, VkFormat format,
                                                           VkImageUsageFlags usage, VkImageAspectFlags aspect,
                                                           const std::string& what) {
  AttachmentImage a;
  VkImageCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO;
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = format;
  info.extent = {width, height, 1};
  info.mipLevels = 1;
  info.arrayLayers = 1;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = usage;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  VkImage image = VK_NULL_HANDLE;
  check(vkCreateImage(device.get(), &info, nullptr, &image), "vkCreateImage", cat("the ", width, " x ", height, " ", what));
  a.image = ImageHandle(device.get(), image);
  device.name(VK_OBJECT_TYPE_IMAGE, image, what);
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(device.get(), image, &req);
  a.memory = device.allocate_memory(req, kDeviceMemory, what);
  check(vkBindImageMemory(device.get(), image, a.memory.get(), 0), "vkBindImageMemory", what);
  VkImageViewCreateInfo view{};
  view.sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO;
  view.image = image;
  view.viewType = VK_IMAGE_VIEW_TYPE_2D;
  view.format = format;
  view.subresourceRange = {aspect, 0, 1, 0, 1};
  VkImageView v = VK_NULL_HANDLE;
  check(vkCreateImageView(device.get(), &view, nullptr, &v), "vkCreateImageView", what);
  a.view = ImageView(device.get(), v);
  return a;
}

void Renderer::ensure_target(RenderTarget& t, std::uint32_t width, std::uint32_t height,
                                            const std::string& what) {
  if (t && t.width == width && t.height == height) return;
  if (&t == &offscreen) frame_buffers_.clear();  // they name the framebuffer about to go
  t = RenderTarget{};
  t.color = create_attachment(width, height, kColorFormat,
                              VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                              VK_IMAGE_ASPECT_COLOR_BIT, what + " colour");
  t.depth = create_attachment(width, height, depth_format, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT,
                              VK_IMAGE_ASPECT_DEPTH_BIT, what + " depth");
  const VkImageView views[2] = {t.color.view.get(), t.depth.view.get()};
  VkFramebufferCreateInfo info{};
  info.sType = VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO;
  info.renderPass = render_pass.get();
  info.attachmentCount = 2;
  info.pAttachments = views;
  info.width = width;
  info.height = height;
  info.layers = 1;
  VkFramebuffer fb = VK_NULL_HANDLE;
  check(vkCreateFramebuffer(device.get(), &info, nullptr, &fb), "vkCreateFramebuffer", what);
  t.framebuffer = Framebuffer(device.get(), fb);
  t.width = width;
  t.height = height;
}

void Renderer::write_uniforms(std::size_t slot, const DrawSettings& s) {
  const draw::DrawParams params = draw::make_params(s, draw::ClipConvention::vulkan);
  AllocatedBuffer& u = uniforms.at(slot);
  std::memcpy(u.mapped, &params, sizeof(params));
  device.flush(u, "the draw parameters");
}

void Renderer::record_draw(VkCommandBuffer cb, const RenderTarget& target, std::size_t slot,
                           const DrawSettings& s, const DrawInputs& in) {
  const VkBuffer position = in.position;
  const VkBuffer field = in.field;
  const std::uint32_t n = in.particles;

  // Compute (or the upload's transfer) wrote what the vertex input now reads (RAW).
  if (in.barriers) {
    std::vector<VkBufferMemoryBarrier> reads = {
        buffer_barrier(position, VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT,
                       VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT)};
    if (field != position)
      reads.push_back(buffer_barrier(field, VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT,
                                     VK_ACCESS_VERTEX_ATTRIBUTE_READ_BIT));
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_VERTEX_INPUT_BIT, 0, 0, nullptr, static_cast<std::uint32_t>(reads.size()),
                         reads.data(), 0, nullptr);
  }

  VkClearValue clear[2]{};
  std::copy(s.background, s.background + 4, clear[0].color.float32);
  clear[1].depthStencil = {1.0f, 0};
  VkRenderPassBeginInfo rp{};
  rp.sType = VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO;
  rp.renderPass = render_pass.get();
  rp.framebuffer = target.framebuffer.get();
  rp.renderArea = {{0, 0}, {target.width, target.height}};
  rp.clearValueCount = 2;
  rp.pClearValues = clear;
  vkCmdBeginRenderPass(cb, &rp, VK_SUBPASS_CONTENTS_INLINE);
  vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline(s.field, s.round_points));
  const VkViewport viewport{0.0f, 0.0f, static_cast<float>(target.width), static_cast<float>(target.height), 0.0f, 1.0f};
  const VkRect2D scissor{{0, 0}, {target.width, target.height}};
  vkCmdSetViewport(cb, 0, 1, &viewport);
  vkCmdSetScissor(cb, 0, 1, &scissor);
  vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline_layout.get(), 0, 1, &sets.at(slot), 0, nullptr);
  if (s.box_outline) {
    // First, so that particles at the same depth (2D) cover it.
    if (!outline_pipeline)
      outline_pipeline = Pipeline(device.get(), create_pipeline(draw::kFieldVertexColor, false, true, "box outline"));
    if (!outline_buffer.buffer) {
      const std::vector<float>& vertices = in.box_outline;
      outline_buffer = device.create_buffer(vertices.size() * sizeof(float), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT,
                                            kUploadMemory, "box outline vertices");
      std::memcpy(outline_buffer.mapped, vertices.data(), vertices.size() * sizeof(float));
      device.flush(outline_buffer, "the box outline");
      outline_vertices = static_cast<std::uint32_t>(vertices.size() * sizeof(float) / draw::kOutlineStride);
    }
    vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, outline_pipeline.get());
    const VkBuffer lines = outline_buffer.buffer.get();
    const VkDeviceSize zero = 0;
    vkCmdBindVertexBuffers(cb, 0, 1, &lines, &zero);
    vkCmdDraw(cb, outline_vertices, 1, 0, 0);
    vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline(s.field, s.round_points));
  }
  const VkBuffer vertex_buffers[2] = {position, field};
  const VkDeviceSize offsets[2] = {0, 0};
  vkCmdBindVertexBuffers(cb, 0, 2, vertex_buffers, offsets);
  vkCmdDraw(cb, n, 1, 0, 0);
  vkCmdEndRenderPass(cb);

  // The next step's compute passes (and clears) overwrite what the vertex input read (WAR): an
  // execution dependency is all a write-after-read needs.
  if (in.barriers)
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_VERTEX_INPUT_BIT,
                         VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0,
                         nullptr, 0, nullptr);
}

VkCommandBuffer Renderer::frame_commands(const DrawSettings& s, int frames, const DrawInputs& in,
                                         const std::function<void(VkCommandBuffer)>& record_step) {
  if (!frame_buffers_.empty() && !same_commands(s, frame_settings_)) frame_buffers_.clear();
  for (auto it = frame_buffers_.begin(); it != frame_buffers_.end(); ++it)
    if (it->first == frames) {
      std::rotate(it, it + 1, frame_buffers_.end());
      return frame_buffers_.back().second.get();
    }
  constexpr std::size_t kCachedBuffers = 4;  // a benchmark's warm-up and timed batch, the remainder
  if (frame_buffers_.size() >= kCachedBuffers) frame_buffers_.erase(frame_buffers_.begin());
  ensure_target(offscreen, s.width, s.height, "offscreen frame");
  CommandBuffer buffer = device.allocate_commands(VK_NULL_HANDLE, "for drawing");
  VkCommandBuffer cb = buffer.get();
  // Simultaneous use: a batch of more frames lists this buffer several times in one submission.
  begin_commands(cb, VK_COMMAND_BUFFER_USAGE_SIMULTANEOUS_USE_BIT, "for drawing");
  for (int f = 0; f < frames; ++f) {
    record_step(cb);
    record_draw(cb, offscreen, 0, s, in);
  }
  end_commands(cb, cat("recording ", frames, " frames"));
  frame_settings_ = s;
  frame_buffers_.emplace_back(frames, std::move(buffer));
  return cb;
}

void Renderer::draw(const DrawSettings& s, const DrawInputs& in) {
  ensure_target(offscreen, s.width, s.height, "offscreen frame");
  write_uniforms(0, s);
  drawn = false;
  device.submit_and_wait([&](VkCommandBuffer cb) { record_draw(cb, offscreen, 0, s, in); }, "drawing the particles",
                         kDrawTimeoutSeconds);
  drawn = true;
}

Image Renderer::read_image() {
  if (!drawn) throw Error("vulkan backend: read_image before any frame was drawn");
  const RenderTarget& t = offscreen;
  const VkDeviceSize bytes = VkDeviceSize{t.width} * t.height * 4;
  if (image_readback.size < bytes)
    image_readback = device.create_buffer(bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, kReadbackMemory, "image readback");
  const VkBuffer readback = image_readback.buffer.get();
  device.submit_and_wait(
      [&](VkCommandBuffer cb) {
        // The render pass left the image in TRANSFER_SRC_OPTIMAL, its writes made visible to
        // transfer reads by its external dependency.
        VkBufferImageCopy region{};
        region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
        region.imageExtent = {t.width, t.height, 1};
        vkCmdCopyImageToBuffer(cb, t.color.image.get(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback, 1, &region);
        const VkBufferMemoryBarrier to_host =
            buffer_barrier(readback, VK_ACCESS_TRANSFER_WRITE_BIT, VK_ACCESS_HOST_READ_BIT);
        vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 0, nullptr, 1, &to_host,
                             0, nullptr);
      },
      "reading the frame back", kDrawTimeoutSeconds);
  device.invalidate(image_readback, "reading the frame back");
  Image image;
  image.width = t.width;
  image.height = t.height;
  // Framebuffer row 0 is the top row (y = -1 in Vulkan's clip space, +1 in DrawSettings').
  image.rgba.resize(bytes);
  std::memcpy(image.rgba.data(), image_readback.mapped, bytes);
  return image;
}

}  // namespace sph::vulkan
