# Adopting a device the caller owns, from Python: the test creates its own Vulkan instance and
# device with plain Vulkan calls (ctypes on libvulkan, with the Khronos validation layer and its
# own debug messenger), hands them to vircam.Gpu.adopt, remaps (and casts depth), lets vircam go,
# then uses and destroys its device itself. The results equal those on vircam's own device, byte
# for byte, and validation reports nothing from start to end. The second test enables optional
# features on its device (VkPhysicalDeviceFeatures + Vulkan11/12Features) and passes them in.
import ctypes
import gc

import numpy as np
import pytest

import vircam
from conftest import random_image

VK_SUCCESS = 0
c_u32, c_void, c_char = ctypes.c_uint32, ctypes.c_void_p, ctypes.c_char_p


class AppInfo(ctypes.Structure):
    _fields_ = [("sType", c_u32), ("pNext", c_void), ("pApplicationName", c_char), ("applicationVersion", c_u32),
                ("pEngineName", c_char), ("engineVersion", c_u32), ("apiVersion", c_u32)]


class InstanceInfo(ctypes.Structure):
    _fields_ = [("sType", c_u32), ("pNext", c_void), ("flags", c_u32), ("pApplicationInfo", ctypes.POINTER(AppInfo)),
                ("enabledLayerCount", c_u32), ("ppEnabledLayerNames", ctypes.POINTER(c_char)),
                ("enabledExtensionCount", c_u32), ("ppEnabledExtensionNames", ctypes.POINTER(c_char))]


class CallbackData(ctypes.Structure):  # VkDebugUtilsMessengerCallbackDataEXT, up to pMessage
    _fields_ = [("sType", c_u32), ("pNext", c_void), ("flags", c_u32), ("pMessageIdName", c_char),
                ("messageIdNumber", ctypes.c_int32), ("pMessage", c_char)]


CALLBACK = ctypes.CFUNCTYPE(c_u32, c_u32, c_u32, ctypes.POINTER(CallbackData), c_void)


class MessengerInfo(ctypes.Structure):
    _fields_ = [("sType", c_u32), ("pNext", c_void), ("flags", c_u32), ("messageSeverity", c_u32),
                ("messageType", c_u32), ("pfnUserCallback", CALLBACK), ("pUserData", c_void)]


class QueueInfo(ctypes.Structure):
    _fields_ = [("sType", c_u32), ("pNext", c_void), ("flags", c_u32), ("queueFamilyIndex", c_u32),
                ("queueCount", c_u32), ("pQueuePriorities", ctypes.POINTER(ctypes.c_float))]


class DeviceInfo(ctypes.Structure):
    _fields_ = [("sType", c_u32), ("pNext", c_void), ("flags", c_u32), ("queueCreateInfoCount", c_u32),
                ("pQueueCreateInfos", ctypes.POINTER(QueueInfo)), ("enabledLayerCount", c_u32),
                ("ppEnabledLayerNames", c_void), ("enabledExtensionCount", c_u32),
                ("ppEnabledExtensionNames", c_void), ("pEnabledFeatures", c_void)]


class QueueFamily(ctypes.Structure):
    _fields_ = [("queueFlags", c_u32), ("queueCount", c_u32), ("timestampValidBits", c_u32), ("granularity", c_u32 * 3)]


def check(result, what):
    assert result == VK_SUCCESS, f"{what} returned {result}"


# The optional features vircam knows, as (struct, index of the VkBool32 member) in
# VkPhysicalDeviceFeatures (55 members), VkPhysicalDeviceVulkan11Features (12) and
# VkPhysicalDeviceVulkan12Features (47), as vulkan_core.h orders them.
FEATURES = {"shader_float64": (0, 39), "shader_int64": (0, 40), "shader_int16": (0, 41),
            "storage_buffer_16bit": (1, 0), "storage_buffer_8bit": (2, 2), "shader_float16": (2, 7),
            "shader_int8": (2, 8), "scalar_block_layout": (2, 31), "timeline_semaphore": (2, 37)}


class Features2(ctypes.Structure):  # VkPhysicalDeviceFeatures2
    _fields_ = [("sType", c_u32), ("pNext", c_void), ("b", c_u32 * 55)]


class Vulkan11Features(ctypes.Structure):
    _fields_ = [("sType", c_u32), ("pNext", c_void), ("b", c_u32 * 12)]


class Vulkan12Features(ctypes.Structure):
    _fields_ = [("sType", c_u32), ("pNext", c_void), ("b", c_u32 * 47)]


def feature_chain():
    f2, f11, f12 = Features2(sType=1000059000), Vulkan11Features(sType=49), Vulkan12Features(sType=51)
    f2.pNext = ctypes.cast(ctypes.pointer(f11), c_void)
    f11.pNext = ctypes.cast(ctypes.pointer(f12), c_void)
    return f2, (f2, f11, f12)


class HostDevice:
    """A Vulkan instance (validation layer, debug messenger) and device of the host's own, on lavapipe.
    enable: names of FEATURES to enable where the device has them (self.enabled: those enabled)."""

    def __init__(self, enable=()):
        try:
            vk = ctypes.CDLL("libvulkan.so.1")
        except OSError:
            pytest.fail("libvulkan.so.1 not found (libvulkan1 is a dependency of libvulkan-dev)")
        messages = []

        @CALLBACK
        def on_message(severity, types, data, user):
            messages.append(data.contents.pMessage.decode(errors="replace"))
            return 0

        messenger_info = MessengerInfo(sType=1000128004, messageSeverity=0x100 | 0x1000,  # warning | error
                                       messageType=0x1 | 0x2, pfnUserCallback=on_message)
        app = AppInfo(sType=0, pApplicationName=b"python host", apiVersion=(1 << 22) | (2 << 12))
        layers = (c_char * 1)(b"VK_LAYER_KHRONOS_validation")
        extensions = (c_char * 1)(b"VK_EXT_debug_utils")
        info = InstanceInfo(sType=1, pNext=ctypes.cast(ctypes.pointer(messenger_info), c_void),
                            pApplicationInfo=ctypes.pointer(app), enabledLayerCount=1,
                            ppEnabledLayerNames=layers, enabledExtensionCount=1, ppEnabledExtensionNames=extensions)
        instance = c_void()
        check(vk.vkCreateInstance(ctypes.byref(info), None, ctypes.byref(instance)), "vkCreateInstance")
        vk.vkGetInstanceProcAddr.restype = c_void
        vk.vkGetInstanceProcAddr.argtypes = [c_void, c_char]
        create_messenger = ctypes.CFUNCTYPE(ctypes.c_int, c_void, ctypes.POINTER(MessengerInfo), c_void, ctypes.POINTER(ctypes.c_uint64))(
            vk.vkGetInstanceProcAddr(instance, b"vkCreateDebugUtilsMessengerEXT"))
        destroy_messenger = ctypes.CFUNCTYPE(None, c_void, ctypes.c_uint64, c_void)(
            vk.vkGetInstanceProcAddr(instance, b"vkDestroyDebugUtilsMessengerEXT"))
        messenger = ctypes.c_uint64()
        check(create_messenger(instance, ctypes.byref(messenger_info), None, ctypes.byref(messenger)), "create messenger")

        count = c_u32()
        vk.vkEnumeratePhysicalDevices.argtypes = [c_void, ctypes.POINTER(c_u32), c_void]
        check(vk.vkEnumeratePhysicalDevices(instance, ctypes.byref(count), None), "vkEnumeratePhysicalDevices")
        devices = (c_void * count.value)()
        check(vk.vkEnumeratePhysicalDevices(instance, ctypes.byref(count), devices), "vkEnumeratePhysicalDevices")
        vk.vkGetPhysicalDeviceProperties.argtypes = [c_void, c_void]
        physical = None
        for d in devices:  # lavapipe, as the default device is on a machine without a GPU
            props = ctypes.create_string_buffer(2048)
            vk.vkGetPhysicalDeviceProperties(d, props)
            if b"llvmpipe" in props.raw[20:276]:
                physical = d
        if physical is None:
            physical = devices[0]
        vk.vkGetPhysicalDeviceQueueFamilyProperties.argtypes = [c_void, ctypes.POINTER(c_u32), c_void]
        vk.vkGetPhysicalDeviceQueueFamilyProperties(physical, ctypes.byref(count), None)
        families = (QueueFamily * count.value)()
        vk.vkGetPhysicalDeviceQueueFamilyProperties(physical, ctypes.byref(count), families)
        family = next(i for i, f in enumerate(families) if f.queueFlags & 0x2)  # VK_QUEUE_COMPUTE_BIT
        priority = ctypes.c_float(1.0)
        queue_info = QueueInfo(sType=2, queueFamilyIndex=family, queueCount=1, pQueuePriorities=ctypes.pointer(priority))
        has, keep = feature_chain()
        vk.vkGetPhysicalDeviceFeatures2.argtypes = [c_void, c_void]
        vk.vkGetPhysicalDeviceFeatures2(physical, ctypes.byref(has))
        use, self._chain = feature_chain()  # kept alive with the device info
        self.enabled = []
        for name in enable:
            struct, index = FEATURES[name]
            if keep[struct].b[index]:
                self._chain[struct].b[index] = 1
                self.enabled.append(name)
        device_info = DeviceInfo(sType=3, pNext=ctypes.cast(ctypes.pointer(use), c_void) if enable else None,
                                 queueCreateInfoCount=1, pQueueCreateInfos=ctypes.pointer(queue_info))
        device, queue = c_void(), c_void()
        vk.vkCreateDevice.argtypes = [c_void, c_void, c_void, c_void]
        check(vk.vkCreateDevice(physical, ctypes.byref(device_info), None, ctypes.byref(device)), "vkCreateDevice")
        vk.vkGetDeviceQueue.argtypes = [c_void, c_u32, c_u32, c_void]
        vk.vkGetDeviceQueue(device, family, 0, ctypes.byref(queue))
        self.vk, self.messages, self._keep = vk, messages, (on_message, messenger_info)
        self.instance, self.messenger, self.destroy_messenger = instance, messenger, destroy_messenger
        self.physical, self.family, self.device, self.queue = physical, family, device, queue

    def adopt(self, **kwargs):
        return vircam.Gpu.adopt(self.instance.value, self.physical, self.device.value, self.family, self.queue.value,
                                **kwargs)

    def use_and_destroy(self):
        """vircam is gone: the device is still the host's to use and destroy."""
        vk = self.vk
        vk.vkDeviceWaitIdle.argtypes = [c_void]
        check(vk.vkDeviceWaitIdle(self.device), "vkDeviceWaitIdle")
        vk.vkDestroyDevice.argtypes = [c_void, c_void]
        vk.vkDestroyDevice(self.device, None)
        self.destroy_messenger(self.instance, self.messenger.value, None)
        vk.vkDestroyInstance.argtypes = [c_void, c_void]
        vk.vkDestroyInstance(self.instance, None)


def test_a_host_owned_device_is_adopted_used_and_left_to_its_owner():
    host = HostDevice()
    pano = random_image((32, 64, 3), np.uint8, seed=11)
    cam = vircam.Camera.from_params("pinhole", 24, 20, dict(fx=14, fy=14, cx=12, cy=10))
    gpu = host.adopt()
    assert gpu.adopted and "llvmpipe" in gpu.name
    assert not any(gpu.features.values())  # nothing claimed, nothing assumed
    remapper = vircam.Remapper(gpu)
    resident = remapper.upload(pano)
    out, mask = remapper.run(resident, cam, rotate=(20, 5, 0))
    ref, ref_mask = vircam.remap(pano, cam, rotate=(20, 5, 0))  # vircam's own device
    np.testing.assert_array_equal(out, ref)
    np.testing.assert_array_equal(mask, ref_mask)
    del resident, remapper, gpu
    gc.collect()
    host.use_and_destroy()
    assert host.messages == []


def test_adopt_with_the_features_the_host_enabled():
    host = HostDevice(enable=FEATURES)
    assert "shader_int64" in host.enabled and "scalar_block_layout" in host.enabled  # lavapipe has them
    with pytest.raises(ValueError, match="unknown feature 'shader_int128'.*timeline_semaphore"):
        host.adopt(features=["shader_int128"])
    gpu = host.adopt(features=host.enabled)
    assert gpu.features == {name: name in host.enabled for name in FEATURES}
    assert host.adopt(features={"shader_int64": True, "shader_int16": False}).features["shader_int16"] is False
    # the operations run on it as on vircam's own device
    pano = random_image((32, 64, 3), np.uint8, seed=12)
    cam = vircam.Camera.from_params("pinhole", 24, 20, dict(fx=14, fy=14, cx=12, cy=10))
    out, mask = vircam.Remapper(gpu).run(pano, cam, rotate=(-30, 10, 2))
    ref, ref_mask = vircam.remap(pano, cam, rotate=(-30, 10, 2))
    np.testing.assert_array_equal(out, ref)
    np.testing.assert_array_equal(mask, ref_mask)
    box = vircam.Mesh([[0, 0, 2], [1, 0, 2], [0, 1, 2]], [[0, 1, 2]])
    depth = vircam.RaycastScene(box, gpu=gpu).depth(cam, np.eye(4), ids=True)
    ref_depth = vircam.RaycastScene(box).depth(cam, np.eye(4), ids=True)
    for key in ("depth", "mask", "ids"):
        np.testing.assert_array_equal(depth[key], ref_depth[key])
    assert depth["mask"].any()
    del gpu
    gc.collect()
    host.use_and_destroy()
    assert host.messages == []

